// Batched EAF: over a designs x poses grid (design-major) and over (design, pose) pairs.
// One invocation per sample; 2-D dispatch, index = (wid.y * nwg.x + wid.x) * EAF_WG + lid.

struct EafParams {
    // Samples in this chunk.
    count: u32,
    // Poses per design (grid).
    n_poses: u32,
    pad0: u32,
    pad1: u32,
}

@group(0) @binding(0) var<uniform> params: EafParams;
@group(0) @binding(1) var<storage, read> designs: array<Design>;
@group(0) @binding(2) var<storage, read> poses: array<Pose>;
@group(0) @binding(3) var<storage, read_write> out_eaf: array<real>;
@group(0) @binding(4) var<storage, read_write> out_status: array<u32>;

fn store(i: u32, e: Eval) {
    out_eaf[i] = e.eaf;
    out_status[i] = e.status;
}

@compute @workgroup_size(EAF_WG)
fn eaf_grid(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = (wid.y * nwg.x + wid.x) * EAF_WG + lid;
    if (i >= params.count) {
        return;
    }
    let di = i / params.n_poses;
    let pi = i - di * params.n_poses;
    let p = poses[pi];
    store(i, eval_pose(designs[di], pose_position(p), p.r));
}

@compute @workgroup_size(EAF_WG)
fn eaf_pairs(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = (wid.y * nwg.x + wid.x) * EAF_WG + lid;
    if (i >= params.count) {
        return;
    }
    let p = poses[i];
    store(i, eval_pose(designs[i], pose_position(p), p.r));
}
