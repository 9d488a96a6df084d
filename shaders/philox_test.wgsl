// Test kernel: Philox blocks of consecutive (trial, draw block) counters, 4 words each.
// Block i is trial first + i / DRAW_BLOCKS, draw block i % DRAW_BLOCKS.

struct PhiloxParams {
    seed_lo: u32,
    seed_hi: u32,
    trial_lo: u32,
    trial_hi: u32,
    count: u32,
    pad0: u32,
    pad1: u32,
    pad2: u32,
}

@group(0) @binding(0) var<uniform> pp: PhiloxParams;
@group(0) @binding(1) var<storage, read_write> words: array<vec4<u32>>;

@compute @workgroup_size(PHILOX_WG)
fn philox_blocks(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = (wid.y * nwg.x + wid.x) * PHILOX_WG + lid;
    if (i >= pp.count) {
        return;
    }
    let dt = i / DRAW_BLOCKS;
    let lo = pp.trial_lo + dt;
    let carry = select(0u, 1u, lo < dt);
    let counter = vec4<u32>(lo, pp.trial_hi + carry, i % DRAW_BLOCKS, 0u);
    words[i] = philox4x32_10(counter, vec2<u32>(pp.seed_lo, pp.seed_hi));
}
