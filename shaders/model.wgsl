// The accuracy model of MODEL.md in `real` (f32 or f64, set by the generated header):
// inverse kinematics, workspace flags, the determinant shortcut
// EAF = prod_i sqrt(c_i^2 + 3) / |det G|, G rows [n_i^T, (n_i x B_iC)^T] (src/accuracy.rs), and
// the unit-free singularity verdict on Gs, G with its moment columns divided by the platform
// length L: q = F^6 / |det Gs| (F^2 the squared Frobenius norm of Gs) against the thresholds of
// src/gpu/layout.rs DeviceVerdict; a pose the device cannot decide gets STATUS_UNDECIDED and is
// evaluated in f64 on the host.
// Trigonometry is done on the host: designs arrive as per-chain geometry, poses as rotation
// matrices. Struct layouts mirror src/gpu/layout.rs (checked by tests/gpu_shaders.rs).

// One design's geometry (src/geometry.rs), chain i at [3i, 3i + 3).
struct Design {
    a0: array<real, 18>,
    a: array<real, 18>,
    bp: array<real, 18>,
    l: array<real, CHAINS>,
    lambda_max: real,
    // Region centre height (GEAF only).
    centre_z: real,
    // The platform length L of the singularity verdict (R_B for a nominal design).
    platform_length: real,
    // 1 when the census measures the design (0: a generated design without a region, or one
    // whose region the host decides).
    region: real,
}

// A pose: position of OC and the row-major rotation matrix R.
struct Pose {
    p: array<real, 3>,
    r: array<real, 9>,
}

// What one pose evaluation found (not stored in memory).
struct Eval {
    eaf: real,
    status: u32,
    // max over chains of max(-lambda, lambda - lambda_max), 0 floor; only when reachable.
    excess: real,
    in_stroke: bool,
    // Slider positions and platform joints B_i (base frame); only when reachable.
    lambda: array<real, CHAINS>,
    b: array<vec3<real>, CHAINS>,
}

fn v3(x: array<real, 18>, i: u32) -> vec3<real> {
    return vec3<real>(x[3u * i], x[3u * i + 1u], x[3u * i + 2u]);
}

// det of a row-major 6x6 matrix: Gaussian elimination with partial pivoting, written out in
// straight-line code (generated once; every index a constant, so the matrix can live in
// registers): the pivot row is brought up by compare-and-select swaps (the first largest
// |entry| wins, as a pivot search would pick it), each swap flipping the sign. A zero pivot
// column gives 0.
fn det6(m_in: array<real, 36>) -> real {
    var m00 = m_in[6u * 0u + 0u];
    var m01 = m_in[6u * 0u + 1u];
    var m02 = m_in[6u * 0u + 2u];
    var m03 = m_in[6u * 0u + 3u];
    var m04 = m_in[6u * 0u + 4u];
    var m05 = m_in[6u * 0u + 5u];
    var m10 = m_in[6u * 1u + 0u];
    var m11 = m_in[6u * 1u + 1u];
    var m12 = m_in[6u * 1u + 2u];
    var m13 = m_in[6u * 1u + 3u];
    var m14 = m_in[6u * 1u + 4u];
    var m15 = m_in[6u * 1u + 5u];
    var m20 = m_in[6u * 2u + 0u];
    var m21 = m_in[6u * 2u + 1u];
    var m22 = m_in[6u * 2u + 2u];
    var m23 = m_in[6u * 2u + 3u];
    var m24 = m_in[6u * 2u + 4u];
    var m25 = m_in[6u * 2u + 5u];
    var m30 = m_in[6u * 3u + 0u];
    var m31 = m_in[6u * 3u + 1u];
    var m32 = m_in[6u * 3u + 2u];
    var m33 = m_in[6u * 3u + 3u];
    var m34 = m_in[6u * 3u + 4u];
    var m35 = m_in[6u * 3u + 5u];
    var m40 = m_in[6u * 4u + 0u];
    var m41 = m_in[6u * 4u + 1u];
    var m42 = m_in[6u * 4u + 2u];
    var m43 = m_in[6u * 4u + 3u];
    var m44 = m_in[6u * 4u + 4u];
    var m45 = m_in[6u * 4u + 5u];
    var m50 = m_in[6u * 5u + 0u];
    var m51 = m_in[6u * 5u + 1u];
    var m52 = m_in[6u * 5u + 2u];
    var m53 = m_in[6u * 5u + 3u];
    var m54 = m_in[6u * 5u + 4u];
    var m55 = m_in[6u * 5u + 5u];
    var det: real = 1.0;
    var zero = false;
    var best: real;
    var sw: bool;
    var t: real;
    var f: real;
    var piv: real;
    // Column 0.
    best = abs(m00);
    sw = abs(m10) > best;
    best = select(best, abs(m10), sw);
    t = m00; m00 = select(m00, m10, sw); m10 = select(m10, t, sw);
    t = m01; m01 = select(m01, m11, sw); m11 = select(m11, t, sw);
    t = m02; m02 = select(m02, m12, sw); m12 = select(m12, t, sw);
    t = m03; m03 = select(m03, m13, sw); m13 = select(m13, t, sw);
    t = m04; m04 = select(m04, m14, sw); m14 = select(m14, t, sw);
    t = m05; m05 = select(m05, m15, sw); m15 = select(m15, t, sw);
    det = select(det, -det, sw);
    sw = abs(m20) > best;
    best = select(best, abs(m20), sw);
    t = m00; m00 = select(m00, m20, sw); m20 = select(m20, t, sw);
    t = m01; m01 = select(m01, m21, sw); m21 = select(m21, t, sw);
    t = m02; m02 = select(m02, m22, sw); m22 = select(m22, t, sw);
    t = m03; m03 = select(m03, m23, sw); m23 = select(m23, t, sw);
    t = m04; m04 = select(m04, m24, sw); m24 = select(m24, t, sw);
    t = m05; m05 = select(m05, m25, sw); m25 = select(m25, t, sw);
    det = select(det, -det, sw);
    sw = abs(m30) > best;
    best = select(best, abs(m30), sw);
    t = m00; m00 = select(m00, m30, sw); m30 = select(m30, t, sw);
    t = m01; m01 = select(m01, m31, sw); m31 = select(m31, t, sw);
    t = m02; m02 = select(m02, m32, sw); m32 = select(m32, t, sw);
    t = m03; m03 = select(m03, m33, sw); m33 = select(m33, t, sw);
    t = m04; m04 = select(m04, m34, sw); m34 = select(m34, t, sw);
    t = m05; m05 = select(m05, m35, sw); m35 = select(m35, t, sw);
    det = select(det, -det, sw);
    sw = abs(m40) > best;
    best = select(best, abs(m40), sw);
    t = m00; m00 = select(m00, m40, sw); m40 = select(m40, t, sw);
    t = m01; m01 = select(m01, m41, sw); m41 = select(m41, t, sw);
    t = m02; m02 = select(m02, m42, sw); m42 = select(m42, t, sw);
    t = m03; m03 = select(m03, m43, sw); m43 = select(m43, t, sw);
    t = m04; m04 = select(m04, m44, sw); m44 = select(m44, t, sw);
    t = m05; m05 = select(m05, m45, sw); m45 = select(m45, t, sw);
    det = select(det, -det, sw);
    sw = abs(m50) > best;
    best = select(best, abs(m50), sw);
    t = m00; m00 = select(m00, m50, sw); m50 = select(m50, t, sw);
    t = m01; m01 = select(m01, m51, sw); m51 = select(m51, t, sw);
    t = m02; m02 = select(m02, m52, sw); m52 = select(m52, t, sw);
    t = m03; m03 = select(m03, m53, sw); m53 = select(m53, t, sw);
    t = m04; m04 = select(m04, m54, sw); m54 = select(m54, t, sw);
    t = m05; m05 = select(m05, m55, sw); m55 = select(m55, t, sw);
    det = select(det, -det, sw);
    zero = zero || !(best > 0.0);
    piv = select(m00, 1.0, zero);
    det = det * piv;
    f = m10 / piv;
    m11 = m11 - f * m01;
    m12 = m12 - f * m02;
    m13 = m13 - f * m03;
    m14 = m14 - f * m04;
    m15 = m15 - f * m05;
    f = m20 / piv;
    m21 = m21 - f * m01;
    m22 = m22 - f * m02;
    m23 = m23 - f * m03;
    m24 = m24 - f * m04;
    m25 = m25 - f * m05;
    f = m30 / piv;
    m31 = m31 - f * m01;
    m32 = m32 - f * m02;
    m33 = m33 - f * m03;
    m34 = m34 - f * m04;
    m35 = m35 - f * m05;
    f = m40 / piv;
    m41 = m41 - f * m01;
    m42 = m42 - f * m02;
    m43 = m43 - f * m03;
    m44 = m44 - f * m04;
    m45 = m45 - f * m05;
    f = m50 / piv;
    m51 = m51 - f * m01;
    m52 = m52 - f * m02;
    m53 = m53 - f * m03;
    m54 = m54 - f * m04;
    m55 = m55 - f * m05;
    // Column 1.
    best = abs(m11);
    sw = abs(m21) > best;
    best = select(best, abs(m21), sw);
    t = m11; m11 = select(m11, m21, sw); m21 = select(m21, t, sw);
    t = m12; m12 = select(m12, m22, sw); m22 = select(m22, t, sw);
    t = m13; m13 = select(m13, m23, sw); m23 = select(m23, t, sw);
    t = m14; m14 = select(m14, m24, sw); m24 = select(m24, t, sw);
    t = m15; m15 = select(m15, m25, sw); m25 = select(m25, t, sw);
    det = select(det, -det, sw);
    sw = abs(m31) > best;
    best = select(best, abs(m31), sw);
    t = m11; m11 = select(m11, m31, sw); m31 = select(m31, t, sw);
    t = m12; m12 = select(m12, m32, sw); m32 = select(m32, t, sw);
    t = m13; m13 = select(m13, m33, sw); m33 = select(m33, t, sw);
    t = m14; m14 = select(m14, m34, sw); m34 = select(m34, t, sw);
    t = m15; m15 = select(m15, m35, sw); m35 = select(m35, t, sw);
    det = select(det, -det, sw);
    sw = abs(m41) > best;
    best = select(best, abs(m41), sw);
    t = m11; m11 = select(m11, m41, sw); m41 = select(m41, t, sw);
    t = m12; m12 = select(m12, m42, sw); m42 = select(m42, t, sw);
    t = m13; m13 = select(m13, m43, sw); m43 = select(m43, t, sw);
    t = m14; m14 = select(m14, m44, sw); m44 = select(m44, t, sw);
    t = m15; m15 = select(m15, m45, sw); m45 = select(m45, t, sw);
    det = select(det, -det, sw);
    sw = abs(m51) > best;
    best = select(best, abs(m51), sw);
    t = m11; m11 = select(m11, m51, sw); m51 = select(m51, t, sw);
    t = m12; m12 = select(m12, m52, sw); m52 = select(m52, t, sw);
    t = m13; m13 = select(m13, m53, sw); m53 = select(m53, t, sw);
    t = m14; m14 = select(m14, m54, sw); m54 = select(m54, t, sw);
    t = m15; m15 = select(m15, m55, sw); m55 = select(m55, t, sw);
    det = select(det, -det, sw);
    zero = zero || !(best > 0.0);
    piv = select(m11, 1.0, zero);
    det = det * piv;
    f = m21 / piv;
    m22 = m22 - f * m12;
    m23 = m23 - f * m13;
    m24 = m24 - f * m14;
    m25 = m25 - f * m15;
    f = m31 / piv;
    m32 = m32 - f * m12;
    m33 = m33 - f * m13;
    m34 = m34 - f * m14;
    m35 = m35 - f * m15;
    f = m41 / piv;
    m42 = m42 - f * m12;
    m43 = m43 - f * m13;
    m44 = m44 - f * m14;
    m45 = m45 - f * m15;
    f = m51 / piv;
    m52 = m52 - f * m12;
    m53 = m53 - f * m13;
    m54 = m54 - f * m14;
    m55 = m55 - f * m15;
    // Column 2.
    best = abs(m22);
    sw = abs(m32) > best;
    best = select(best, abs(m32), sw);
    t = m22; m22 = select(m22, m32, sw); m32 = select(m32, t, sw);
    t = m23; m23 = select(m23, m33, sw); m33 = select(m33, t, sw);
    t = m24; m24 = select(m24, m34, sw); m34 = select(m34, t, sw);
    t = m25; m25 = select(m25, m35, sw); m35 = select(m35, t, sw);
    det = select(det, -det, sw);
    sw = abs(m42) > best;
    best = select(best, abs(m42), sw);
    t = m22; m22 = select(m22, m42, sw); m42 = select(m42, t, sw);
    t = m23; m23 = select(m23, m43, sw); m43 = select(m43, t, sw);
    t = m24; m24 = select(m24, m44, sw); m44 = select(m44, t, sw);
    t = m25; m25 = select(m25, m45, sw); m45 = select(m45, t, sw);
    det = select(det, -det, sw);
    sw = abs(m52) > best;
    best = select(best, abs(m52), sw);
    t = m22; m22 = select(m22, m52, sw); m52 = select(m52, t, sw);
    t = m23; m23 = select(m23, m53, sw); m53 = select(m53, t, sw);
    t = m24; m24 = select(m24, m54, sw); m54 = select(m54, t, sw);
    t = m25; m25 = select(m25, m55, sw); m55 = select(m55, t, sw);
    det = select(det, -det, sw);
    zero = zero || !(best > 0.0);
    piv = select(m22, 1.0, zero);
    det = det * piv;
    f = m32 / piv;
    m33 = m33 - f * m23;
    m34 = m34 - f * m24;
    m35 = m35 - f * m25;
    f = m42 / piv;
    m43 = m43 - f * m23;
    m44 = m44 - f * m24;
    m45 = m45 - f * m25;
    f = m52 / piv;
    m53 = m53 - f * m23;
    m54 = m54 - f * m24;
    m55 = m55 - f * m25;
    // Column 3.
    best = abs(m33);
    sw = abs(m43) > best;
    best = select(best, abs(m43), sw);
    t = m33; m33 = select(m33, m43, sw); m43 = select(m43, t, sw);
    t = m34; m34 = select(m34, m44, sw); m44 = select(m44, t, sw);
    t = m35; m35 = select(m35, m45, sw); m45 = select(m45, t, sw);
    det = select(det, -det, sw);
    sw = abs(m53) > best;
    best = select(best, abs(m53), sw);
    t = m33; m33 = select(m33, m53, sw); m53 = select(m53, t, sw);
    t = m34; m34 = select(m34, m54, sw); m54 = select(m54, t, sw);
    t = m35; m35 = select(m35, m55, sw); m55 = select(m55, t, sw);
    det = select(det, -det, sw);
    zero = zero || !(best > 0.0);
    piv = select(m33, 1.0, zero);
    det = det * piv;
    f = m43 / piv;
    m44 = m44 - f * m34;
    m45 = m45 - f * m35;
    f = m53 / piv;
    m54 = m54 - f * m34;
    m55 = m55 - f * m35;
    // Column 4.
    best = abs(m44);
    sw = abs(m54) > best;
    best = select(best, abs(m54), sw);
    t = m44; m44 = select(m44, m54, sw); m54 = select(m54, t, sw);
    t = m45; m45 = select(m45, m55, sw); m55 = select(m55, t, sw);
    det = select(det, -det, sw);
    zero = zero || !(best > 0.0);
    piv = select(m44, 1.0, zero);
    det = det * piv;
    f = m54 / piv;
    m55 = m55 - f * m45;
    // Column 5.
    zero = zero || !(abs(m55) > 0.0);
    piv = select(m55, 1.0, zero);
    det = det * piv;
    return select(det, 0.0, zero);
}

// EAF and status of one pose (position `pos`, rotation `r`) of design `d`: STATUS_UNDECIDED
// where the verdict is left to the host.
fn eval_pose(d: Design, pos: vec3<real>, r: array<real, 9>) -> Eval {
    var out: Eval;
    out.eaf = 0.0;
    out.status = STATUS_OK;
    out.excess = 0.0;
    out.in_stroke = true;
    var g: array<real, 36>;
    var num: real = 1.0;
    // The force rows' share of the squared Frobenius norm: six unit rows.
    var frob2 = real(CHAINS);
    var cos_low = false;
    var cos_ok = true;
    // A chain's reach or stroke within the device's rounding of its limit.
    var open = false;
    let len = d.platform_length;
    let inv_len = 1.0 / len;
    for (var i = 0u; i < CHAINS; i++) {
        let bp = v3(d.bp, i);
        let b = pos + vec3<real>(
            r[0] * bp.x + r[1] * bp.y + r[2] * bp.z,
            r[3] * bp.x + r[4] * bp.y + r[5] * bp.z,
            r[6] * bp.x + r[7] * bp.y + r[8] * bp.z,
        );
        let a = v3(d.a, i);
        let dd = b - v3(d.a0, i);
        let ad = dot(a, dd);
        let l = d.l[i];
        let dd2 = dot(dd, dd);
        let disc = ad * ad - dd2 + l * l;
        // Reachability and stroke within the device's rounding of their limits are open (the
        // margins of src/gpu/layout.rs WorkspaceMargins: the discriminant within WS_IK_TOL S
        // of the exact one, lambda within WS_IK_TOL (|a.d| + s + S / s)); the host decides.
        let scale = ad * ad + dd2 + l * l;
        if (disc < -WS_IK_TOL * scale || disc != disc) {
            out.status = STATUS_UNREACHABLE;
            out.excess = 0.0;
            out.in_stroke = false;
            return out;
        }
        open = open || !(disc > WS_IK_TOL * scale);
        let root = sqrt(max(disc, 0.0));
        let lambda = ad - root;
        let margin = WS_IK_TOL * (abs(ad) + root + scale / max(root, WS_IK_TOL * l));
        open = open || !(abs(lambda) > margin && abs(lambda - d.lambda_max) > margin);
        out.lambda[i] = lambda;
        out.b[i] = b;
        let n = (dd - lambda * a) / l;
        // With |a| = 1: a . n = (a . d - lambda) / l = sqrt(disc) / l, and |n| = 1 (the slim
        // inverse kinematics of src/fast/kernel.rs: no product with a, no cancellation).
        let c = root / l;
        if (!(lambda >= 0.0 && lambda <= d.lambda_max)) {
            out.in_stroke = false;
        }
        out.excess = max(out.excess, max(-lambda, lambda - d.lambda_max));
        // Moment row of the scaled G.
        let m = cross(n, pos - b) * inv_len;
        g[6u * i] = n.x;
        g[6u * i + 1u] = n.y;
        g[6u * i + 2u] = n.z;
        g[6u * i + 3u] = m.x;
        g[6u * i + 4u] = m.y;
        g[6u * i + 5u] = m.z;
        num = num * sqrt(c * c + 3.0);
        frob2 = frob2 + dot(m, m);
        cos_low = cos_low || !(c >= COS_SINGULAR);
        cos_ok = cos_ok && c >= COS_REGULAR;
    }
    if (open) {
        out.status = STATUS_UNDECIDED;
        return out;
    }
    // |det Gs|; |det G| = |det Gs| L^3.
    let det_s = abs(det6(g));
    let q = frob2 * frob2 * frob2 / det_s;
    let regular = cos_ok && !cos_low && q <= Q_REGULAR;
    let singular = DECIDES_SINGULAR && (cos_low || q > Q_SINGULAR);
    if (singular) {
        out.status = STATUS_SINGULAR;
        return out;
    }
    if (!regular) {
        out.status = STATUS_UNDECIDED;
        return out;
    }
    out.status = select(STATUS_OUT_OF_STROKE, STATUS_OK, out.in_stroke);
    out.eaf = num / (det_s * len * len * len);
    return out;
}

fn pose_position(p: Pose) -> vec3<real> {
    return vec3<real>(p.p[0], p.p[1], p.p[2]);
}
