// Designs generated on the device (src/engine/levels.rs LevelTable): one invocation per design
// picks a level of each free variable from its flat index (a grid: mixed-radix digits added to
// the chunk's first design's; a list: the same entry of every table), builds the geometry of
// src/geometry.rs from the per-level values the host prepared in f64 (lengths, sines and
// cosines: SPIR-V has no f64 trigonometry), the region centre height (z_limits, centre_height),
// the platform length, and the static constraints of src/constraints.rs static_measures
// (R_0 >= R_B, both joint chords, the actuator spacing of neighbouring rails; the bounds were
// checked per level on the host). A verdict within GEN_BAND_* of its limit is left to the host
// (GEN_STATIC_HOST, GEN_REGION_UNSURE), which recomputes the design in f64.

// One level of one variable, prepared on the host in f64.
struct GenLevel {
    // The value in model units (mm; rad for angles).
    value: real,
    // cos and sin of the angle (beta, alpha); of psi / 2 for psi.
    c: real,
    s: real,
    // h: the radial distance sqrt(r_a^2 - h^2 / 4) of the rail start points; psi: sin((120 deg
    // - psi) / 2) (the between-pairs chord).
    extra: real,
    // 1 when the level is outside its variable's bounds.
    bound_fail: real,
    pad0: real,
    // psi: cos and sin of theta_k + s psi / 2 per chain (the platform joints' angles).
    phi_c: array<real, CHAINS>,
    phi_s: array<real, CHAINS>,
}

@group(0) @binding(0) var<uniform> gp: GenParams;
@group(0) @binding(1) var<storage, read> consts: GenConsts;
@group(0) @binding(2) var<storage, read> levels: array<GenLevel>;
@group(0) @binding(3) var<storage, read_write> gen_designs: array<Design>;
@group(0) @binding(4) var<storage, read_write> gen_statics: array<GenStatics>;

fn var_offset(v: u32) -> u32 {
    return table_offset(gp, v);
}

fn var_count(v: u32) -> u32 {
    return table_count(gp, v);
}

// The level entry of variable `v` for design `k` of the chunk.
fn level_of(v: u32, at: u32) -> GenLevel {
    return levels[var_offset(v) + at];
}

fn sq(x: real) -> real {
    return x * x;
}

// Distance between segments p0-p1 and q0-q1 as src/collision.rs segment_distance_flat takes
// it: the four end-point projections and the lines' closest pair when inside both segments.
fn rail_distance(p0: vec3<real>, p1: vec3<real>, q0: vec3<real>, q1: vec3<real>) -> real {
    let d1 = p1 - p0;
    let d2 = q1 - q0;
    let a = dot(d1, d1);
    let e = dot(d2, d2);
    var t0: real = 0.0;
    var t1: real = 0.0;
    var s0: real = 0.0;
    var s1: real = 0.0;
    if (e > 0.0) {
        t0 = clamp(dot(p0 - q0, d2) / e, 0.0, 1.0);
        t1 = clamp(dot(p1 - q0, d2) / e, 0.0, 1.0);
    }
    if (a > 0.0) {
        s0 = clamp(dot(q0 - p0, d1) / a, 0.0, 1.0);
        s1 = clamp(dot(q1 - p0, d1) / a, 0.0, 1.0);
    }
    var best = dot(p0 - (q0 + t0 * d2), p0 - (q0 + t0 * d2));
    let c1 = (p0 + d1) - (q0 + t1 * d2);
    best = min(best, dot(c1, c1));
    let c2 = (p0 + s0 * d1) - q0;
    best = min(best, dot(c2, c2));
    let c3 = (p0 + s1 * d1) - (q0 + d2);
    best = min(best, dot(c3, c3));
    let b = dot(d1, d2);
    let r = p0 - q0;
    let c = dot(d1, r);
    let f = dot(d2, r);
    let denom = a * e - b * b;
    if (denom > 0.0) {
        let s = (b * f - c * e) / denom;
        let t = (a * f - b * c) / denom;
        if (s >= 0.0 && s <= 1.0 && t >= 0.0 && t <= 1.0) {
            let c4 = (p0 + s * d1) - (q0 + t * d2);
            best = min(best, dot(c4, c4));
        }
    }
    return sqrt(best);
}

// Whether `value` is within the band of `limit` (relative to `scale`): the verdict is the
// host's.
fn unsure(value: real, limit: real, scale: real) -> bool {
    return !(abs(value - limit) > GEN_BAND_STATIC * scale);
}

@compute @workgroup_size(GEN_WG)
fn design_gen(
    @builtin(global_invocation_id) gid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
) {
    let k = gid.y * nwg.x * GEN_WG + gid.x;
    if (k >= gp.n) {
        return;
    }
    let lv = design_levels(gp, k);
    let lh = level_of(0u, lv[0]);
    let lbeta = level_of(1u, lv[1]);
    let lpsi = level_of(2u, lv[2]);
    let ll = level_of(3u, lv[3]);
    let lrb = level_of(4u, lv[4]);
    let lalpha = level_of(5u, lv[5]);
    let h = lh.value;
    let radial = lh.extra;
    let l = ll.value;
    let r_b = lrb.value;
    let lambda_max = consts.lambda_max;

    // Geometry (src/geometry.rs Geometry::from_design).
    var d: Design;
    let ez = vec3<real>(0.0, 0.0, 1.0);
    for (var i = 0u; i < CHAINS; i++) {
        let pair = i / 2u;
        let side = select(real(1.0), real(-1.0), i % 2u == 0u);
        let ct = consts.theta_c[pair];
        let st = consts.theta_s[pair];
        let u = vec3<real>(ct, st, 0.0);
        let t = vec3<real>(-st, ct, 0.0);
        let a0 = radial * u + side * (h / 2.0) * t;
        let a = lbeta.c * (-lalpha.c * u + side * lalpha.s * t) + lbeta.s * ez;
        let bp = r_b * vec3<real>(lpsi.phi_c[i], lpsi.phi_s[i], 0.0);
        d.a0[3u * i] = a0.x;
        d.a0[3u * i + 1u] = a0.y;
        d.a0[3u * i + 2u] = a0.z;
        d.a[3u * i] = a.x;
        d.a[3u * i + 1u] = a.y;
        d.a[3u * i + 2u] = a.z;
        d.bp[3u * i] = bp.x;
        d.bp[3u * i + 1u] = bp.y;
        d.bp[3u * i + 2u] = bp.z;
        d.l[i] = l;
    }
    d.lambda_max = lambda_max;

    // Region centre (Geometry::z_limits, region::centre_height).
    var flags = 0u;
    var lo: real = -CLEARANCE_NONE;
    var hi: real = CLEARANCE_NONE;
    var reaches = true;
    var sure = true;
    var centroid = vec3<real>(0.0);
    for (var i = 0u; i < CHAINS; i++) {
        let a0 = v3(d.a0, i);
        let a = v3(d.a, i);
        let bp = v3(d.bp, i);
        centroid += bp;
        var z: array<real, 2>;
        for (var e = 0u; e < 2u; e++) {
            let lam: real = select(0.0, lambda_max, e == 1u);
            let q = bp - a0 - lam * a;
            let qq = q.x * q.x + q.y * q.y;
            let r2 = l * l - qq;
            sure = sure && abs(r2) > GEN_BAND_REGION * (l * l + qq);
            reaches = reaches && r2 >= 0.0;
            z[e] = -q.z + sqrt(max(r2, 0.0));
        }
        lo = max(lo, min(z[0], z[1]));
        hi = min(hi, max(z[0], z[1]));
    }
    if (!sure) {
        flags |= GEN_REGION_UNSURE;
    } else if (reaches) {
        flags |= GEN_HAS_REGION;
    }
    d.centre_z = select(0.0, lo + (hi - lo) * consts.height_fraction, reaches);
    d.region = select(real(0.0), real(1.0), reaches && sure);
    // Platform length (src/gpu/layout.rs platform_length).
    centroid = centroid / 6.0;
    var spread: real = 0.0;
    for (var i = 0u; i < CHAINS; i++) {
        let r = v3(d.bp, i) - centroid;
        spread += dot(r, r);
    }
    d.platform_length = sqrt(spread / 6.0);
    gen_designs[k] = d;

    // Static constraints (src/constraints.rs static_measures).
    var out: GenStatics;
    var r0: real = CLEARANCE_NONE;
    var gap: real = CLEARANCE_NONE;
    var gap_first = 0u;
    var gap_second = 0u;
    for (var i = 0u; i < CHAINS; i++) {
        let j = (i + 1u) % CHAINS;
        let p0 = v3(d.a0, i);
        let p1 = p0 + lambda_max * v3(d.a, i);
        let q0 = v3(d.a0, j);
        let q1 = q0 + lambda_max * v3(d.a, j);
        r0 = min(r0, sqrt(p1.x * p1.x + p1.y * p1.y));
        let dist = rail_distance(p0, p1, q0, q1);
        if (dist < gap) {
            gap = dist;
            gap_first = i;
            gap_second = j;
        }
    }
    let pair_chord = 2.0 * r_b * lpsi.s;
    let between_chord = 2.0 * r_b * lpsi.extra;
    let scale = consts.r_a + lambda_max + r_b;
    let bounds = lh.bound_fail + lbeta.bound_fail + lpsi.bound_fail + ll.bound_fail
        + lrb.bound_fail + lalpha.bound_fail;
    let js = consts.joint_spacing;
    if (bounds > 0.0 || unsure(r0, r_b, scale) || unsure(pair_chord, js, scale)
        || unsure(between_chord, js, scale) || unsure(gap, consts.actuator_width, scale)) {
        flags |= GEN_STATIC_HOST;
    }
    flags |= select(0u, GEN_ARCH, r0 < r_b);
    flags |= select(0u, GEN_PAIR, pair_chord < js);
    flags |= select(0u, GEN_BETWEEN, between_chord < js);
    flags |= select(0u, GEN_GAP, gap < consts.actuator_width);
    out.r0 = r0;
    out.pair = pair_chord;
    out.between = between_chord;
    out.gap = gap;
    out.gap_first = gap_first;
    out.gap_second = gap_second;
    out.flags = flags;
    out.pad0 = 0u;
    gen_statics[k] = out;
}
