// The full sweep's reduction on the device (src/engine/summary.rs LevelSummary): one workgroup
// per tile of RED_WG designs of a chunk, after design_gen and geaf_census in the same
// submission. Each invocation turns its design's census and static verdicts into the verdict
// of src/engine/mod.rs Assessment::from_parts (the workspace rule, the static constraints,
// then the link rule only where all else holds), then the tile is reduced to:
// * a mask of the designs the host must assess (a verdict within the device's rounding, a link
//   clearance within its band of the limit, a pose left undecided in a design whose region is
//   otherwise in the workspace, a GEAF sum out of range): they are in none of the counts below;
// * designs per violated constraint (bit KIND_* of the verdict) and the feasible count;
// * per level entry j of the table (variable v, level l): designs evaluated and feasible, the
//   least EAF sum and the compensated sum of the EAF sums of the feasible ones, in design order
//   (the host divides by the pose count, as GeafResult::finish does);
// * the tile's best `top` feasible designs by (EAF sum, index), sorted.
// Counts are exact; every sum is one fixed sequence of operations, so the output does not
// depend on scheduling.

struct ReduceParams {
    // Region poses (each certain design's census counts them all).
    n_poses: u32,
    // Best designs kept per tile (at most RED_WG).
    top: u32,
    // Level entries of the table (the generator's `levels`).
    n_stats: u32,
    pad0: u32,
}

@group(0) @binding(0) var<uniform> gp: GenParams;
@group(0) @binding(1) var<uniform> rp: ReduceParams;
@group(0) @binding(2) var<storage, read> consts: GenConsts;
@group(0) @binding(3) var<storage, read> census: array<Census>;
@group(0) @binding(4) var<storage, read> gen_statics: array<GenStatics>;
// [tile][RED_LEVELS + 2 n_stats + top]: mask, violations, feasible, (evaluated, feasible) per
// level entry, the tile-local index of each best design (RED_EMPTY where none).
@group(0) @binding(5) var<storage, read_write> tile_counts: array<u32>;
// [tile][3 n_stats + top]: (least sum, sum, compensation) per level entry, the best designs'
// sums.
@group(0) @binding(6) var<storage, read_write> tile_sums: array<real>;

// Per design: its verdict bits, RED_CERTAIN and RED_FEASIBLE_BIT.
var<workgroup> sh_state: array<u32, RED_WG>;
var<workgroup> sh_sum: array<real, RED_WG>;
var<workgroup> sh_levels: array<u32, 6 * RED_WG>;
var<workgroup> sh_mask: array<atomic<u32>, RED_MASK_WORDS>;
var<workgroup> sh_violations: array<atomic<u32>, KIND_COUNT>;
var<workgroup> sh_feasible: atomic<u32>;

fn bit(kind: u32) -> u32 {
    return 1u << kind;
}

@compute @workgroup_size(RED_WG)
fn full_reduce(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) t: u32,
) {
    let tile = wid.y * nwg.x + wid.x;
    let k = tile * RED_WG + t;
    if (t < RED_MASK_WORDS) {
        atomicStore(&sh_mask[t], 0u);
    }
    if (t < KIND_COUNT) {
        atomicStore(&sh_violations[t], 0u);
    }
    if (t == 0u) {
        atomicStore(&sh_feasible, 0u);
    }
    workgroupBarrier();

    // The verdict of design k (src/engine/mod.rs Assessment::from_parts).
    var state = 0u;
    var sum = real(0.0);
    if (k < gp.n) {
        let st = gen_statics[k];
        let has_region = (st.flags & GEN_HAS_REGION) != 0u;
        var host = (st.flags & (GEN_REGION_UNSURE | GEN_STATIC_HOST)) != 0u;
        var bits = 0u;
        var link = CLEARANCE_NONE;
        if (has_region) {
            let c = census[k];
            if (rp.n_poses == 0u || c.unreachable + c.out_of_stroke + c.singular != 0u) {
                bits |= bit(KIND_WORKSPACE);
            } else {
                // Undecided poses matter only where the workspace rule holds so far: the host's
                // counts only add to the device's, so a violation found here stands.
                host = host || c.undecided != 0u;
            }
            sum = c.sum;
            link = min(c.link_rail, c.link_link);
        } else {
            // No region: the workspace constraint.
            bits |= bit(KIND_WORKSPACE);
        }
        if ((st.flags & GEN_ARCH) != 0u) {
            bits |= bit(KIND_ARCHITECTURE);
        }
        if ((st.flags & (GEN_PAIR | GEN_BETWEEN)) != 0u) {
            bits |= bit(KIND_JOINT_SPACING);
        }
        if ((st.flags & GEN_GAP) != 0u) {
            bits |= bit(KIND_ACTUATOR_SPACING);
        }
        // The link rule counts only where every other constraint holds; a clearance within
        // the device's band of the limit is measured again on the host in f64
        // (gpu/kernels/geaf.rs decided_links).
        if (bits == 0u) {
            if (link < consts.link_limit) {
                bits |= bit(KIND_LINK_INTERFERENCE);
            }
            let band = GEN_BAND_STATIC * (consts.r_a + consts.lambda_max);
            host = host || !(abs(link - consts.link_limit) > band);
        }
        let feasible = bits == 0u;
        // A feasible sum out of range is the host's (its GEAF may not be finite).
        host = host || (feasible && !(sum < CLEARANCE_NONE));
        if (host) {
            atomicOr(&sh_mask[t / 32u], 1u << (t % 32u));
        } else {
            state = bits | RED_CERTAIN | select(0u, RED_FEASIBLE_BIT, feasible);
            for (var c = 0u; c < KIND_COUNT; c++) {
                if ((bits & bit(c)) != 0u) {
                    atomicAdd(&sh_violations[c], 1u);
                }
            }
            if (feasible) {
                atomicAdd(&sh_feasible, 1u);
            }
        }
        let lv = design_levels(gp, k);
        for (var v = 0u; v < 6u; v++) {
            sh_levels[6u * t + v] = table_offset(gp, v) + lv[v];
        }
    }
    sh_state[t] = state;
    sh_sum[t] = sum;
    workgroupBarrier();

    let stride_c = RED_LEVELS + 2u * rp.n_stats + rp.top;
    let stride_s = 3u * rp.n_stats + rp.top;
    let oc = tile * stride_c;
    let os = tile * stride_s;
    if (t < RED_MASK_WORDS) {
        tile_counts[oc + RED_MASK + t] = atomicLoad(&sh_mask[t]);
    }
    if (t < KIND_COUNT) {
        tile_counts[oc + RED_VIOLATIONS + t] = atomicLoad(&sh_violations[t]);
    }
    let feasible_count = atomicLoad(&sh_feasible);
    if (t == 0u) {
        tile_counts[oc + RED_FEASIBLE] = feasible_count;
    }

    // Level entry j (of variable v): the tile's designs in order.
    for (var j = t; j < rp.n_stats; j += RED_WG) {
        var v = 0u;
        for (var u = 1u; u < 6u; u++) {
            if (j >= table_offset(gp, u)) {
                v = u;
            }
        }
        var evaluated = 0u;
        var feasible = 0u;
        var least = CLEARANCE_NONE;
        var hl = vec2<real>(0.0, 0.0);
        for (var s = 0u; s < RED_WG; s++) {
            if ((sh_state[s] & RED_CERTAIN) == 0u || sh_levels[6u * s + v] != j) {
                continue;
            }
            evaluated += 1u;
            if ((sh_state[s] & RED_FEASIBLE_BIT) != 0u) {
                feasible += 1u;
                let x = sh_sum[s];
                least = min(least, x);
                hl = neumaier(hl, x);
            }
        }
        tile_counts[oc + RED_LEVELS + 2u * j] = evaluated;
        tile_counts[oc + RED_LEVELS + 2u * j + 1u] = feasible;
        tile_sums[os + 3u * j] = least;
        tile_sums[os + 3u * j + 1u] = hl.x;
        tile_sums[os + 3u * j + 2u] = hl.y;
    }

    // The best designs: rank by (sum, index) among the tile's feasible ones.
    let top_c = oc + RED_LEVELS + 2u * rp.n_stats;
    let top_s = os + 3u * rp.n_stats;
    if (t < rp.top && t >= feasible_count) {
        tile_counts[top_c + t] = RED_EMPTY;
        tile_sums[top_s + t] = real(0.0);
    }
    if ((state & RED_FEASIBLE_BIT) != 0u) {
        var rank = 0u;
        for (var s = 0u; s < RED_WG; s++) {
            let x = sh_sum[s];
            if ((sh_state[s] & RED_FEASIBLE_BIT) != 0u && (x < sum || (x == sum && s < t))) {
                rank += 1u;
            }
        }
        if (rank < rp.top) {
            tile_counts[top_c + rank] = t;
            tile_sums[top_s + rank] = sum;
        }
    }
}
