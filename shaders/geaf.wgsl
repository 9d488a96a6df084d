// GEAF census per design: one workgroup per design walks the region poses (relative to the
// design's centre (0, 0, centre_z)) and reduces in a fixed tree order to one Census.

struct GeafParams {
    // Designs in this chunk.
    n_designs: u32,
    // Region poses in this chunk.
    n_poses: u32,
    pad0: u32,
    pad1: u32,
}

// Workspace census of one design over the poses of a chunk (src/accuracy.rs GeafResult).
struct Census {
    // Sum of EAF over poses that are neither unreachable nor singular.
    sum: real,
    stroke_excess: real,
    unreachable: u32,
    out_of_stroke: u32,
    singular: u32,
    pad0: u32,
}

@group(0) @binding(0) var<uniform> gp: GeafParams;
@group(0) @binding(1) var<storage, read> designs: array<Design>;
@group(0) @binding(2) var<storage, read> region: array<Pose>;
@group(0) @binding(3) var<storage, read_write> census: array<Census>;

var<workgroup> sh_sum: array<real, GEAF_WG>;
var<workgroup> sh_excess: array<real, GEAF_WG>;
var<workgroup> sh_counts: array<vec3<u32>, GEAF_WG>;

@compute @workgroup_size(GEAF_WG)
fn geaf_census(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let di = wid.y * nwg.x + wid.x;
    if (di >= gp.n_designs) {
        return;
    }
    let d = designs[di];
    var sum: real = 0.0;
    var excess: real = 0.0;
    var counts = vec3<u32>(0u);
    for (var p = lid; p < gp.n_poses; p += GEAF_WG) {
        let rp = region[p];
        let pos = vec3<real>(rp.p[0], rp.p[1], d.centre_z + rp.p[2]);
        let e = eval_pose(d, pos, rp.r);
        if (e.status == STATUS_UNREACHABLE) {
            counts.x += 1u;
        } else {
            excess = max(excess, e.excess);
            if (!e.in_stroke) {
                counts.y += 1u;
            }
            if (e.status == STATUS_SINGULAR) {
                counts.z += 1u;
            } else {
                sum += e.eaf;
            }
        }
    }
    sh_sum[lid] = sum;
    sh_excess[lid] = excess;
    sh_counts[lid] = counts;
    workgroupBarrier();
    for (var s = GEAF_WG / 2u; s > 0u; s >>= 1u) {
        if (lid < s) {
            sh_sum[lid] += sh_sum[lid + s];
            sh_excess[lid] = max(sh_excess[lid], sh_excess[lid + s]);
            sh_counts[lid] += sh_counts[lid + s];
        }
        workgroupBarrier();
    }
    if (lid == 0u) {
        var c: Census;
        c.sum = sh_sum[0];
        c.stroke_excess = sh_excess[0];
        c.unreachable = sh_counts[0].x;
        c.out_of_stroke = sh_counts[0].y;
        c.singular = sh_counts[0].z;
        c.pad0 = 0u;
        census[di] = c;
    }
}
