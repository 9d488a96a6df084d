// The designs of a level table by flat index (src/engine/levels.rs LevelTable), shared by the
// design generator and the full sweep's reduction: the table's uniform, a design's level of
// each variable, and the generator's static verdicts.

struct GenParams {
    // Designs in this chunk.
    n: u32,
    // 1: list indexing; 0: grid.
    list: u32,
    // Grid axes (variables with more than one level or named by the grid).
    n_axes: u32,
    // List: index of the chunk's first design.
    first: u32,
    // Per variable (src/design Var::ALL order, [v / 4][v % 4]): its first entry in `levels`,
    // its level count, and (grid) the level of the chunk's first design.
    offset: array<vec4<u32>, 2>,
    count: array<vec4<u32>, 2>,
    start: array<vec4<u32>, 2>,
    // Grid: the variable at each digit position, fastest first.
    axis: array<vec4<u32>, 2>,
}

// What every design of the table shares.
struct GenConsts {
    r_a: real,
    lambda_max: real,
    joint_spacing: real,
    actuator_width: real,
    height_fraction: real,
    // The link clearance limit (mm) rounded up to `real`: a clearance d is below the host's
    // f64 limit exactly when d < link_limit (the full sweep's reduction).
    link_limit: real,
    // cos and sin of theta_k = 120 deg * k.
    theta_c: array<real, 3>,
    theta_s: array<real, 3>,
}

fn table_count(p: GenParams, v: u32) -> u32 {
    return p.count[v / 4u][v % 4u];
}

fn table_offset(p: GenParams, v: u32) -> u32 {
    return p.offset[v / 4u][v % 4u];
}

// The level of each variable of design k of the chunk: a grid adds the mixed-radix digits of k
// to the chunk's first design's; a list takes entry first + k of every table with levels.
fn design_levels(p: GenParams, k: u32) -> array<u32, 6> {
    var lv = array<u32, 6>(0u, 0u, 0u, 0u, 0u, 0u);
    if (p.list == 1u) {
        for (var v = 0u; v < 6u; v++) {
            // A variable without levels has one entry (the base's); a list of one design too.
            lv[v] = select(0u, p.first + k, table_count(p, v) > 1u);
        }
    } else {
        var rest = k;
        var carry = 0u;
        for (var a = 0u; a < p.n_axes; a++) {
            let v = p.axis[a / 4u][a % 4u];
            let n = table_count(p, v);
            let digit = p.start[v / 4u][v % 4u] + rest % n + carry;
            rest = rest / n;
            lv[v] = digit % n;
            carry = digit / n;
        }
    }
    return lv;
}

// The static constraints of one design: values, the closest rails, and GEN_* flags.
struct GenStatics {
    r0: real,
    pair: real,
    between: real,
    gap: real,
    gap_first: u32,
    gap_second: u32,
    flags: u32,
    pad0: u32,
}

