// Monte Carlo on the device (always f32; E is computed on the host in f64 and uploaded as f32).
//
// mc_draw: invocation i draws the 48 errors of trial first + i with Philox (the draw order of
// src/montecarlo.rs) into eps (zeros beyond the trial count).
// mc_rows: workgroup (x = block of MC_BLOCK trials, y = group of MC_ROWS_WG rows of E);
// invocation (pose, j) computes dX_j = E_j eps for each trial of the block in trial order and
// writes the block partial (sum, sum of squares, max |dX|).
// mc_group: invocation (group, pose, q) sums the blocks of one group of MC_GROUP blocks in
// block order (compensated), the groups of a chunk in parallel; a group begun in the previous
// chunk starts from the accumulator's carry.
// mc_merge: invocation (pose, q) folds the chunk's complete groups into the running
// accumulator in group order and keeps an unfinished last group as the carry.
// Every sum is thus the same fixed sequence of operations (blocks in order within a group,
// groups in order), so the result does not depend on how the trials were cut into chunks,
// and the serial depth of a chunk of B blocks is MC_GROUP + B / MC_GROUP, not B.

struct McParams {
    first_lo: u32,
    first_hi: u32,
    trials_lo: u32,
    trials_hi: u32,
    n_poses: u32,
    n_blocks: u32,
    seed_lo: u32,
    seed_hi: u32,
    actuator: f32,
    link: f32,
    platform_joint: f32,
    base_joint: f32,
    rail_alignment: f32,
    // 1 when the chunk holds the last block of the run (its last group is complete).
    last_chunk: u32,
    pad1: u32,
    pad2: u32,
}

@group(0) @binding(0) var<uniform> mp: McParams;
// [pose][row j][column k], POSE_COMPONENTS x ERROR_SOURCES (E_ENTRIES) per pose.
@group(0) @binding(1) var<storage, read> emat: array<f32>;
// [block][pose][MC_PARTIAL_STRIDE]: sum at MC_SUM, sum_sq at MC_SUM_SQ, max_abs at MC_MAX_ABS
// (POSE_COMPONENTS each); then as many again: the compensations of the group sums, which
// mc_group writes at its group's first block (the value in the first half).
@group(0) @binding(2) var<storage, read_write> partials: array<f32>;
// [pose][MC_ACC_STRIDE]: running value[MC_PARTIAL_STRIDE], compensation[MC_PARTIAL_STRIDE],
// then the carry (value, compensation) of a group the chunk left unfinished.
@group(0) @binding(3) var<storage, read_write> acc: array<f32>;
// [trial in chunk][ERROR_SOURCES]: the error vectors of the chunk, in the column order of E.
@group(0) @binding(4) var<storage, read_write> eps: array<f32>;

var<workgroup> sh_eps: array<vec4<f32>, EPS_VEC4 * MC_BLOCK>;

@compute @workgroup_size(MC_DRAW_WG)
fn mc_draw(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let off = (wid.y * nwg.x + wid.x) * MC_DRAW_WG + lid;
    if (off >= mp.n_blocks * MC_BLOCK) {
        return;
    }
    // Trial index (64-bit as lo, hi) and whether it is below the trial count.
    let t_lo = mp.first_lo + off;
    let t_hi = mp.first_hi + select(0u, 1u, t_lo < off);
    let valid = t_hi < mp.trials_hi || (t_hi == mp.trials_hi && t_lo < mp.trials_lo);
    let o = off * ERROR_SOURCES;
    draw_trial(
        o,
        valid,
        vec2<u32>(mp.seed_lo, mp.seed_hi),
        t_lo,
        t_hi,
        mp.actuator,
        mp.link,
        mp.platform_joint,
        mp.base_joint,
        mp.rail_alignment,
    );
}

fn erow(o: u32) -> vec4<f32> {
    return vec4<f32>(emat[o], emat[o + 1u], emat[o + 2u], emat[o + 3u]);
}

@compute @workgroup_size(MC_ROWS_WG)
fn mc_rows(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let block = wid.x;
    for (var k = lid; k < EPS_VEC4 * MC_BLOCK; k += MC_ROWS_WG) {
        let o = block * ERROR_SOURCES * MC_BLOCK + 4u * k;
        sh_eps[k] = vec4<f32>(eps[o], eps[o + 1u], eps[o + 2u], eps[o + 3u]);
    }
    workgroupBarrier();
    let row = wid.y * MC_ROWS_WG + lid;
    let p = row / POSE_COMPONENTS;
    let j = row - POSE_COMPONENTS * p;
    if (p >= mp.n_poses) {
        return;
    }
    // Row j of E at pose p, as EPS_VEC4 = 12 vec4 values held in registers (no dynamic
    // indexing; src/gpu/layout.rs asserts EPS_VEC4 == 12 for this unrolled code).
    let eo = p * E_ENTRIES + ERROR_SOURCES * j;
    let e0 = erow(eo);
    let e1 = erow(eo + 4u);
    let e2 = erow(eo + 8u);
    let e3 = erow(eo + 12u);
    let e4 = erow(eo + 16u);
    let e5 = erow(eo + 20u);
    let e6 = erow(eo + 24u);
    let e7 = erow(eo + 28u);
    let e8 = erow(eo + 32u);
    let e9 = erow(eo + 36u);
    let e10 = erow(eo + 40u);
    let e11 = erow(eo + 44u);
    var sum: f32 = 0.0;
    var sq: f32 = 0.0;
    var mx: f32 = 0.0;
    for (var t = 0u; t < MC_BLOCK; t++) {
        let b = EPS_VEC4 * t;
        let dx = ((dot(e0, sh_eps[b]) + dot(e1, sh_eps[b + 1u]))
            + (dot(e2, sh_eps[b + 2u]) + dot(e3, sh_eps[b + 3u])))
            + ((dot(e4, sh_eps[b + 4u]) + dot(e5, sh_eps[b + 5u]))
            + (dot(e6, sh_eps[b + 6u]) + dot(e7, sh_eps[b + 7u])))
            + ((dot(e8, sh_eps[b + 8u]) + dot(e9, sh_eps[b + 9u]))
            + (dot(e10, sh_eps[b + 10u]) + dot(e11, sh_eps[b + 11u])));
        sum += dx;
        sq += dx * dx;
        mx = max(mx, abs(dx));
    }
    let o = (block * mp.n_poses + p) * MC_PARTIAL_STRIDE;
    partials[o + MC_SUM + j] = sum;
    partials[o + MC_SUM_SQ + j] = sq;
    partials[o + MC_MAX_ABS + j] = mx;
}

// Block phase of the chunk in its group (the chunk's first block is first / MC_BLOCK).
fn group_phase() -> u32 {
    return (mp.first_lo / MC_BLOCK) % MC_GROUP;
}

// Groups the chunk touches.
fn chunk_groups() -> u32 {
    return (group_phase() + mp.n_blocks + MC_GROUP - 1u) / MC_GROUP;
}

// The chunk-local first block of local group g.
fn group_start(g: u32) -> u32 {
    return max(g * MC_GROUP, group_phase()) - group_phase();
}

@compute @workgroup_size(MC_GROUP_WG)
fn mc_group(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = (wid.y * nwg.x + wid.x) * MC_GROUP_WG + lid;
    let per_group = mp.n_poses * MC_PARTIAL_STRIDE;
    let g = i / per_group;
    if (g >= chunk_groups()) {
        return;
    }
    let pq = i - g * per_group;
    let p = pq / MC_PARTIAL_STRIDE;
    let q = pq - p * MC_PARTIAL_STRIDE;
    let start = group_start(g);
    let end = min(group_start(g + 1u), mp.n_blocks);
    var hl = vec2<f32>(0.0, 0.0);
    if (g == 0u && group_phase() != 0u) {
        // The group began in the previous chunk.
        let a = p * MC_ACC_STRIDE + 2u * MC_PARTIAL_STRIDE + q;
        hl = vec2<f32>(acc[a], acc[a + MC_PARTIAL_STRIDE]);
    }
    for (var b = start; b < end; b++) {
        let v = partials[(b * mp.n_poses + p) * MC_PARTIAL_STRIDE + q];
        if (q < MC_MAX_ABS) {
            hl = neumaier(hl, v);
        } else {
            hl.x = max(hl.x, v);
        }
    }
    let o = (start * mp.n_poses + p) * MC_PARTIAL_STRIDE + q;
    partials[o] = hl.x;
    partials[mp.n_blocks * per_group + o] = hl.y;
}

@compute @workgroup_size(MC_MERGE_WG)
fn mc_merge(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = (wid.y * nwg.x + wid.x) * MC_MERGE_WG + lid;
    let per_group = mp.n_poses * MC_PARTIAL_STRIDE;
    if (i >= per_group) {
        return;
    }
    let p = i / MC_PARTIAL_STRIDE;
    let q = i - p * MC_PARTIAL_STRIDE;
    let a = p * MC_ACC_STRIDE + q;
    var hl = vec2<f32>(acc[a], acc[a + MC_PARTIAL_STRIDE]);
    let groups = chunk_groups();
    // The last group is unfinished when the chunk ends inside it, before the last block.
    let open_last = mp.last_chunk == 0u && (group_phase() + mp.n_blocks) % MC_GROUP != 0u;
    for (var g = 0u; g < groups; g++) {
        let o = (group_start(g) * mp.n_poses + p) * MC_PARTIAL_STRIDE + q;
        let v = partials[o];
        let c = partials[mp.n_blocks * per_group + o];
        if (g + 1u == groups && open_last) {
            let k = a + 2u * MC_PARTIAL_STRIDE;
            acc[k] = v;
            acc[k + MC_PARTIAL_STRIDE] = c;
        } else if (q < MC_MAX_ABS) {
            hl = neumaier(hl, v);
            hl.y += c;
        } else {
            hl.x = max(hl.x, v);
        }
    }
    acc[a] = hl.x;
    acc[a + MC_PARTIAL_STRIDE] = hl.y;
}
