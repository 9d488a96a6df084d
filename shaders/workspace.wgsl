// The constant-orientation workspace on the device (src/gpu/kernels/workspace.rs): the status of
// one design at every point of a regular grid at one orientation and, where asked, whether the
// largest 3 sigma position error of the analytic covariance is within a limit. Each point is
// generated from its invocation index (one point each); each workgroup packs its points,
// WS_PER_WORD of WS_BITS to a word: PoseStatus::code in the low bits, WS_ACCURATE, WS_ACCURACY_OPEN (the host decides the
// accuracy), or the whole code WS_OPEN (the host decides the point).
//
// Per point and chain (d_i = offset_i + index * step = OC + R B'_i - A_i,0): the loop
// discriminant, lambda_i, n_i, c_i and the row [n_i, (R B'_i x n_i) / L] of the length-scaled
// G (src/error_model.rs); then one elimination of Gs^T with partial pivoting (a tournament of
// swaps, no data-dependent index; every loop has a constant trip count), augmented with e_0,
// e_1, e_2:
// |det Gs| for the singularity verdict (src/gpu/layout.rs DeviceVerdict), and the position rows
// of G^-1 (those of Gs^-1) for var_j = sum_i (G^-1)_ji^2 c_i^2 D_ii (src/position_error.rs).
// Every verdict is taken only where the margins of src/gpu/layout.rs WorkspaceMargins make it
// certain. Struct layouts mirror src/gpu/layout.rs (checked by tests/gpu_shaders.rs).

struct WsParams {
    // Index of the chunk's first point in the grid (a multiple of WS_PER_WORD).
    first: u32,
    // Points in this chunk.
    count: u32,
    // Points per x row and per y column of the grid.
    nx: u32,
    ny: u32,
    // 1: decide the accuracy bit.
    accuracy: u32,
    pad0: u32,
    pad1: u32,
    pad2: u32,
}

// One design at one orientation, chain i at [3i, 3i + 3).
struct WsDesign {
    // d_i at grid index (0, 0, 0).
    offset: array<real, 18>,
    a: array<real, 18>,
    // R B'_i.
    rb: array<real, 18>,
    // R^T, row-major.
    rt: array<real, 9>,
    // Variances of the error sources (um^2, column order of E).
    variances: array<real, ERROR_SOURCES>,
    l: array<real, CHAINS>,
    step: array<real, 3>,
    lambda_max: real,
    platform_length: real,
    max_error_um: real,
    pad0: real,
}

@group(0) @binding(0) var<uniform> wp: WsParams;
@group(0) @binding(1) var<storage, read> wd: WsDesign;
@group(0) @binding(2) var<storage, read_write> codes: array<u32>;

// Columns of the augmented elimination: Gs^T and the three unit vectors e_0, e_1, e_2.
const AUG: u32 = CHAINS + 3u;

// Chain i's vectors, read from the storage buffer (no private copy of the arrays).
fn ws_offset(i: u32) -> vec3<real> {
    return vec3<real>(wd.offset[3u * i], wd.offset[3u * i + 1u], wd.offset[3u * i + 2u]);
}

fn ws_a(i: u32) -> vec3<real> {
    return vec3<real>(wd.a[3u * i], wd.a[3u * i + 1u], wd.a[3u * i + 2u]);
}

fn ws_rb(i: u32) -> vec3<real> {
    return vec3<real>(wd.rb[3u * i], wd.rb[3u * i + 1u], wd.rb[3u * i + 2u]);
}

// c_i^2 D_ii = c^2 s_act + s_link + sum_j (R^T n)_j^2 s_pj + sum_j n_j^2 s_bj of chain i.
fn chain_variance(i: u32, n: vec3<real>, c: real) -> real {
    let nr = vec3<real>(
        wd.rt[0] * n.x + wd.rt[1] * n.y + wd.rt[2] * n.z,
        wd.rt[3] * n.x + wd.rt[4] * n.y + wd.rt[5] * n.z,
        wd.rt[6] * n.x + wd.rt[7] * n.y + wd.rt[8] * n.z,
    );
    let pj = COL_PLATFORM_JOINT + 3u * i;
    let bj = COL_BASE_JOINT + 3u * i;
    let s_pj = vec3<real>(wd.variances[pj], wd.variances[pj + 1u], wd.variances[pj + 2u]);
    let s_bj = vec3<real>(wd.variances[bj], wd.variances[bj + 1u], wd.variances[bj + 2u]);
    return c * c * wd.variances[COL_ACTUATOR + i] + wd.variances[COL_LINK + i]
        + dot(nr * nr, s_pj) + dot(n * n, s_bj);
}

// The code of the point at grid index `idx` (per axis).
fn point_code(idx: vec3<real>) -> u32 {
    let step = vec3<real>(wd.step[0], wd.step[1], wd.step[2]);
    let shift = idx * step;
    let with_accuracy = wp.accuracy != 0u;
    let len = wd.platform_length;
    let inv_len = 1.0 / len;
    let lmax = wd.lambda_max;
    var m: array<real, CHAINS * AUG>;
    var dvar: array<real, 6>;
    var unreachable = false;
    var open = false;
    var out_of_stroke = false;
    var stroke_open = false;
    var delta: real = WS_ROUNDING;
    var frob2: real = 0.0;
    var min_c: real = 1.0;
    // Reachability first (the cheap part, and the verdict of most points outside).
    for (var i = 0u; i < CHAINS; i++) {
        let d = ws_offset(i) + shift;
        let ad = dot(ws_a(i), d);
        let dd = dot(d, d);
        let l = wd.l[i];
        let disc = ad * ad - dd + l * l;
        let tol = WS_IK_TOL * (ad * ad + dd + l * l);
        unreachable = unreachable || disc < -tol;
        // NaN too
        open = open || !(disc > tol);
    }
    if (unreachable) {
        return STATUS_UNREACHABLE;
    }
    if (open) {
        return WS_OPEN;
    }
    for (var i = 0u; i < CHAINS; i++) {
        let d = ws_offset(i) + shift;
        let a = ws_a(i);
        let ad = dot(a, d);
        let dd = dot(d, d);
        let l = wd.l[i];
        let disc = ad * ad - dd + l * l;
        let scale = ad * ad + dd + l * l;
        let s = sqrt(disc);
        let lambda = ad - s;
        let margin = WS_IK_TOL * (abs(ad) + s + scale / s);
        out_of_stroke = out_of_stroke || lambda < -margin || lambda > lmax + margin;
        stroke_open = stroke_open || !(lambda > margin && lambda < lmax - margin);
        // n_i's error (first order): the inputs' rounding |dd| <= ~M u (M the larger of the
        // summands of d) moves n by |dd| (1 + l / s) / l, the discriminant's arithmetic by
        // ~S u / (s l), n's own by ~u: WS_ROUNDING (8 u) on each.
        let big = max(length(ws_offset(i)), length(shift));
        delta = max(delta, WS_ROUNDING * (1.0 + (big / l) * (1.0 + l / s) + scale / (s * l)));
        let n = (d - lambda * a) / l;
        let c = dot(a, n);
        let w = cross(ws_rb(i), n) * inv_len;
        m[i] = n.x;
        m[AUG + i] = n.y;
        m[2u * AUG + i] = n.z;
        m[3u * AUG + i] = w.x;
        m[4u * AUG + i] = w.y;
        m[5u * AUG + i] = w.z;
        frob2 = frob2 + dot(n, n) + dot(w, w);
        min_c = min(min_c, abs(c));
        dvar[i] = chain_variance(i, n, c);
    }
    // Stroke before singularity (PoseStatus::at_position): a point out of stroke needs no
    // determinant.
    if (out_of_stroke) {
        return STATUS_OUT_OF_STROKE;
    }
    if (stroke_open) {
        return WS_OPEN;
    }
    for (var r = 0u; r < CHAINS; r++) {
        for (var j = 0u; j < 3u; j++) {
            m[AUG * r + CHAINS + j] = select(real(0.0), real(1.0), r == j);
        }
    }
    // Elimination of Gs^T: row k takes the largest |entry| of column k by conditional swaps.
    var det: real = 1.0;
    for (var k = 0u; k < CHAINS; k++) {
        for (var r = k + 1u; r < CHAINS; r++) {
            let swap = abs(m[AUG * r + k]) > abs(m[AUG * k + k]);
            for (var c = k; c < AUG; c++) {
                let top = m[AUG * k + c];
                let row = m[AUG * r + c];
                m[AUG * k + c] = select(top, row, swap);
                m[AUG * r + c] = select(row, top, swap);
            }
        }
        let piv = m[AUG * k + k];
        det = det * piv;
        // A zero pivot leaves det = 0 (singular or open); the rest runs on harmlessly.
        let inv = select(real(0.0), 1.0 / piv, abs(piv) > 0.0);
        for (var r = k + 1u; r < CHAINS; r++) {
            let f = m[AUG * r + k] * inv;
            for (var c = k + 1u; c < AUG; c++) {
                m[AUG * r + c] = m[AUG * r + c] - f * m[AUG * k + c];
            }
        }
    }
    let det_s = abs(det);
    let q = frob2 * frob2 * frob2 / det_s;
    let kappa_err = 6.0 * (q / WS_KAPPA_DIVISOR) * delta;
    // |c_i| = |a_i . n_i| is within 2 delta of the exact one (|a_i| = |n_i| = 1).
    let low_cos = min_c + 2.0 * delta < COS_SINGULAR;
    let cos_ok = min_c >= COS_REGULAR + 2.0 * delta && min_c >= COS_SINGULAR + 2.0 * delta;
    let regular = cos_ok && det_s > 0.0 && q <= Q_REGULAR && kappa_err <= WS_DET_CHANGE;
    let singular = DECIDES_SINGULAR
        && (low_cos || ((!(det_s > 0.0) || q > Q_SINGULAR) && delta <= WS_SINGULAR_DELTA));
    if (singular) {
        return STATUS_SINGULAR;
    }
    if (!regular) {
        return WS_OPEN;
    }
    if (!with_accuracy) {
        return STATUS_OK;
    }
    // Back substitution: x_j solves Gs^T x_j = e_j, so x_j[i] = (G^-1)_ji.
    var worst: real = 0.0;
    for (var j = 0u; j < 3u; j++) {
        var x: array<real, 6>;
        var v: real = 0.0;
        for (var rr = 0u; rr < CHAINS; rr++) {
            let r = CHAINS - 1u - rr;
            var acc = m[AUG * r + CHAINS + j];
            for (var c = r + 1u; c < CHAINS; c++) {
                acc = acc - m[AUG * r + c] * x[c];
            }
            x[r] = acc / m[AUG * r + r];
            v = v + x[r] * x[r] * dvar[r];
        }
        worst = max(worst, v);
    }
    let err = 3.0 * sqrt(worst);
    let band = WS_ACCURACY_BAND + kappa_err;
    let lim = wd.max_error_um;
    if (err <= lim * (1.0 - band)) {
        return STATUS_OK | WS_ACCURATE;
    }
    if (err > lim * (1.0 + band)) {
        return STATUS_OK;
    }
    return STATUS_OK | WS_ACCURACY_OPEN;
}

// The words of one workgroup's points (WS_WG points, WS_PER_WORD to a word).
var<workgroup> packed: array<atomic<u32>, WS_WG / WS_PER_WORD>;

@compute @workgroup_size(WS_WG)
fn workspace_points(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let group = wid.y * nwg.x + wid.x;
    let words = WS_WG / WS_PER_WORD;
    if (lid < words) {
        atomicStore(&packed[lid], 0u);
    }
    workgroupBarrier();
    let k = group * WS_WG + lid;
    if (k < wp.count) {
        let g = wp.first + k;
        let ix = g % wp.nx;
        let row = g / wp.nx;
        let iy = row % wp.ny;
        let iz = row / wp.ny;
        let code = point_code(vec3<real>(real(ix), real(iy), real(iz)));
        atomicOr(&packed[lid / WS_PER_WORD], code << (WS_BITS * (lid % WS_PER_WORD)));
    }
    workgroupBarrier();
    let w = group * words + lid;
    if (lid < words && w * WS_PER_WORD < wp.count) {
        codes[w] = atomicLoad(&packed[lid]);
    }
}
