// Exact-kinematics Monte Carlo on the device (f32), in the difference formulation of
// src/exact/machine.rs: the unknown is the small offset x = (u, w) of the true pose from the
// commanded one, the residuals are built from f64-precomputed nominal quantities (n_i, b_i =
// R B'_i, a_i, c_i, 1/(2l), R, G^-1 per region pose, uploaded as f32) and small differences
// only, so micrometre errors on metre-scale geometry keep f32's relative precision.
//
// exact_draw: invocation i draws the 48 errors of trial first + i (the draw order of
// src/montecarlo.rs, as mc_draw) into eps (zeros beyond the trial count).
// exact_solve: invocation (block, pose) runs the trials of its block of EXACT_BLOCK in trial
// order: the linear offset x_lin = G^-1 r (= E d_eps), then the chord method on the nonlinear
// remainder y = x - x_lin, y <- -G^-1 q(x_lin + y), q the residuals less their linear part, until
// the step is below EXACT_TOL_MM (rotation: times the platform length) or below
// EXACT_STEP_RELATIVE times |y| (f32's resolution of y); it writes the block partial (sums of
// x_lin, x_lin^2, y, y^2, x_lin y, largest |x_lin| and |y|, samples, failures, iteration counts).
// The host folds the partials in block order in f64.

struct ExactParams {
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
    last_chunk: u32,
    pad1: u32,
    pad2: u32,
}

// The nominal quantities of one region pose (src/gpu/layout.rs ExactPose); chain i at [3i, 3i + 3).
struct ExactPose {
    n: array<f32, 18>,
    b: array<f32, 18>,
    a: array<f32, 18>,
    c: array<f32, CHAINS>,
    half_inv_l: array<f32, CHAINS>,
    r: array<f32, 9>,
    platform_length: f32,
    g_inv: array<f32, 36>,
}

@group(0) @binding(0) var<uniform> xp: ExactParams;
@group(0) @binding(1) var<storage, read> poses: array<ExactPose>;
// [trial in chunk][ERROR_SOURCES], um.
@group(0) @binding(2) var<storage, read_write> eps: array<f32>;
// [block][pose][EXACT_PARTIAL_STRIDE].
@group(0) @binding(3) var<storage, read_write> partials: array<f32>;

@compute @workgroup_size(EXACT_DRAW_WG)
fn exact_draw(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let off = (wid.y * nwg.x + wid.x) * EXACT_DRAW_WG + lid;
    if (off >= xp.n_blocks * EXACT_BLOCK) {
        return;
    }
    let t_lo = xp.first_lo + off;
    let t_hi = xp.first_hi + select(0u, 1u, t_lo < off);
    let valid = t_hi < xp.trials_hi || (t_hi == xp.trials_hi && t_lo < xp.trials_lo);
    let o = off * ERROR_SOURCES;
    draw_trial(
        o,
        valid,
        vec2<u32>(xp.seed_lo, xp.seed_hi),
        t_lo,
        t_hi,
        xp.actuator,
        xp.link,
        xp.platform_joint,
        xp.base_joint,
        xp.rail_alignment,
    );
}

fn eps3(o: u32) -> vec3<f32> {
    return vec3<f32>(eps[o], eps[o + 1u], eps[o + 2u]) * EXACT_UM_TO_MM;
}

// G^-1 v of pose p, v as (first three, last three).
fn solve_g(p: u32, v0: vec3<f32>, v1: vec3<f32>) -> array<vec3<f32>, 2> {
    var out: array<f32, 6>;
    for (var k = 0u; k < 6u; k++) {
        let o = 6u * k;
        let g0 = vec3<f32>(poses[p].g_inv[o], poses[p].g_inv[o + 1u], poses[p].g_inv[o + 2u]);
        let g1 = vec3<f32>(poses[p].g_inv[o + 3u], poses[p].g_inv[o + 4u], poses[p].g_inv[o + 5u]);
        out[k] = dot(g0, v0) + dot(g1, v1);
    }
    return array<vec3<f32>, 2>(vec3<f32>(out[0], out[1], out[2]), vec3<f32>(out[3], out[4], out[5]));
}

fn max3(v: vec3<f32>) -> f32 {
    return max(max(v.x, v.y), v.z);
}

@compute @workgroup_size(EXACT_SOLVE_WG)
fn exact_solve(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = (wid.y * nwg.x + wid.x) * EXACT_SOLVE_WG + lid;
    if (i >= xp.n_blocks * xp.n_poses) {
        return;
    }
    let block = i / xp.n_poses;
    let p = i - block * xp.n_poses;
    var n: array<vec3<f32>, CHAINS>;
    var b: array<vec3<f32>, CHAINS>;
    var a: array<vec3<f32>, CHAINS>;
    for (var k = 0u; k < CHAINS; k++) {
        n[k] = vec3<f32>(poses[p].n[3u * k], poses[p].n[3u * k + 1u], poses[p].n[3u * k + 2u]);
        b[k] = vec3<f32>(poses[p].b[3u * k], poses[p].b[3u * k + 1u], poses[p].b[3u * k + 2u]);
        a[k] = vec3<f32>(poses[p].a[3u * k], poses[p].a[3u * k + 1u], poses[p].a[3u * k + 2u]);
    }
    let r0 = vec3<f32>(poses[p].r[0], poses[p].r[1], poses[p].r[2]);
    let r1 = vec3<f32>(poses[p].r[3], poses[p].r[4], poses[p].r[5]);
    let r2 = vec3<f32>(poses[p].r[6], poses[p].r[7], poses[p].r[8]);
    let tol_rot = EXACT_TOL_MM / poses[p].platform_length;

    var s_lin0 = vec3<f32>(0.0);
    var s_lin1 = vec3<f32>(0.0);
    var q_lin0 = vec3<f32>(0.0);
    var q_lin1 = vec3<f32>(0.0);
    var m_lin0 = vec3<f32>(0.0);
    var m_lin1 = vec3<f32>(0.0);
    var s_d0 = vec3<f32>(0.0);
    var s_d1 = vec3<f32>(0.0);
    var q_d0 = vec3<f32>(0.0);
    var q_d1 = vec3<f32>(0.0);
    var c_0 = vec3<f32>(0.0);
    var c_1 = vec3<f32>(0.0);
    var m_d0 = vec3<f32>(0.0);
    var m_d1 = vec3<f32>(0.0);
    var samples = 0u;
    var failed = 0u;
    var hist: array<u32, EXACT_HIST>;

    for (var t = 0u; t < EXACT_BLOCK; t++) {
        let off = block * EXACT_BLOCK + t;
        let t_lo = xp.first_lo + off;
        let t_hi = xp.first_hi + select(0u, 1u, t_lo < off);
        let valid = t_hi < xp.trials_hi || (t_hi == xp.trials_hi && t_lo < xp.trials_lo);
        if (!valid) {
            break;
        }
        let o = off * ERROR_SOURCES;
        // db_i = R dCB'_i, the constant part d0_i = db_i - dA_i - dLambda_i a_i of D_i, and
        // r_i = dl_i - n_i.d0_i.
        var db: array<vec3<f32>, CHAINS>;
        var d0: array<vec3<f32>, CHAINS>;
        var dl: array<f32, CHAINS>;
        var rl: array<f32, 6>;
        for (var k = 0u; k < CHAINS; k++) {
            let pj = eps3(o + COL_PLATFORM_JOINT + 3u * k);
            db[k] = vec3<f32>(dot(r0, pj), dot(r1, pj), dot(r2, pj));
            let d_lambda = eps[o + COL_ACTUATOR + k] * EXACT_UM_TO_MM;
            d0[k] = db[k] - eps3(o + COL_BASE_JOINT + 3u * k) - d_lambda * a[k];
            dl[k] = eps[o + COL_LINK + k] * EXACT_UM_TO_MM;
            rl[k] = dl[k] - dot(n[k], d0[k]);
        }
        let xl = solve_g(p, vec3<f32>(rl[0], rl[1], rl[2]), vec3<f32>(rl[3], rl[4], rl[5]));
        var y0 = vec3<f32>(0.0);
        var y1 = vec3<f32>(0.0);
        var converged = false;
        var it = 2u;
        for (; it <= EXACT_ITERATIONS; it++) {
            let u = xl[0] + y0;
            let w = xl[1] + y1;
            let t2 = dot(w, w);
            // sin t / t - 1 and (1 - cos t) / t^2 by their series (t is small here: a rotation
            // error; the closed forms cancel in f32).
            let s1m1 = -t2 / 6.0 * (1.0 - t2 / 20.0 * (1.0 - t2 / 42.0));
            let s2 = 0.5 - t2 / 24.0 * (1.0 - t2 / 30.0 * (1.0 - t2 / 56.0));
            var q: array<f32, 6>;
            for (var k = 0u; k < CHAINS; k++) {
                let v = b[k] + db[k];
                let wv = cross(w, v);
                let wb = cross(w, b[k]);
                // D_i - D_i,lin = (exp([w]x) - I - [w]x) b_i + (exp([w]x) - I) db_i
                // = (s1 - 1) w x v + s2 w x (w x v) + w x db_i (w x db_i directly: as a
                // difference of w x v and w x b_i it would cancel).
                let nonlin = s1m1 * wv + s2 * cross(w, wv) + cross(w, db[k]);
                let d = u + wb + d0[k] + nonlin;
                q[k] = dot(n[k], nonlin) + (dot(d, d) - dl[k] * dl[k]) * poses[p].half_inv_l[k];
            }
            let yn = solve_g(p, vec3<f32>(q[0], q[1], q[2]), vec3<f32>(q[3], q[4], q[5]));
            let st0 = abs(-yn[0] - y0);
            let st1 = abs(-yn[1] - y1);
            y0 = -yn[0];
            y1 = -yn[1];
            let pos = max3(st0);
            let rot = max3(st1);
            let floor_pos = EXACT_STEP_RELATIVE * max3(abs(y0));
            let floor_rot = EXACT_STEP_RELATIVE * max3(abs(y1));
            if ((pos < EXACT_TOL_MM || pos <= floor_pos) && (rot < tol_rot || rot <= floor_rot)) {
                converged = true;
                break;
            }
            if (!(pos <= 1e30 && rot <= 1e30)) {
                break;
            }
        }
        let used = min(it, EXACT_ITERATIONS);
        hist[used] += 1u;
        if (!converged) {
            failed += 1u;
            continue;
        }
        samples += 1u;
        let l0 = xl[0] * EXACT_TO_E_UNITS;
        let l1 = xl[1] * EXACT_TO_E_UNITS;
        let e0 = y0 * EXACT_TO_E_UNITS;
        let e1 = y1 * EXACT_TO_E_UNITS;
        s_lin0 += l0;
        s_lin1 += l1;
        q_lin0 += l0 * l0;
        q_lin1 += l1 * l1;
        m_lin0 = max(m_lin0, abs(l0));
        m_lin1 = max(m_lin1, abs(l1));
        s_d0 += e0;
        s_d1 += e1;
        q_d0 += e0 * e0;
        q_d1 += e1 * e1;
        c_0 += l0 * e0;
        c_1 += l1 * e1;
        m_d0 = max(m_d0, abs(e0));
        m_d1 = max(m_d1, abs(e1));
    }
    let o = i * EXACT_PARTIAL_STRIDE;
    for (var k = 0u; k < 3u; k++) {
        partials[o + EX_SUM_LIN + k] = s_lin0[k];
        partials[o + EX_SUM_LIN + 3u + k] = s_lin1[k];
        partials[o + EX_SUM_SQ_LIN + k] = q_lin0[k];
        partials[o + EX_SUM_SQ_LIN + 3u + k] = q_lin1[k];
        partials[o + EX_MAX_LIN + k] = m_lin0[k];
        partials[o + EX_MAX_LIN + 3u + k] = m_lin1[k];
        partials[o + EX_SUM_DIFF + k] = s_d0[k];
        partials[o + EX_SUM_DIFF + 3u + k] = s_d1[k];
        partials[o + EX_SUM_SQ_DIFF + k] = q_d0[k];
        partials[o + EX_SUM_SQ_DIFF + 3u + k] = q_d1[k];
        partials[o + EX_SUM_CROSS + k] = c_0[k];
        partials[o + EX_SUM_CROSS + 3u + k] = c_1[k];
        partials[o + EX_MAX_DIFF + k] = m_d0[k];
        partials[o + EX_MAX_DIFF + 3u + k] = m_d1[k];
    }
    partials[o + EX_SAMPLES] = f32(samples);
    partials[o + EX_FAILED] = f32(failed);
    for (var k = 0u; k < EXACT_HIST; k++) {
        partials[o + EX_HIST + k] = f32(hist[k]);
    }
}
