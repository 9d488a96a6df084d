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
    l: array<real, 6>,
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
    lambda: array<real, 6>,
    b: array<vec3<real>, 6>,
}

fn v3(x: array<real, 18>, i: u32) -> vec3<real> {
    return vec3<real>(x[3u * i], x[3u * i + 1u], x[3u * i + 2u]);
}

// det of a row-major 6x6 matrix, Gaussian elimination with partial pivoting.
fn det6(m_in: array<real, 36>) -> real {
    var m = m_in;
    var det: real = 1.0;
    for (var k = 0u; k < 6u; k++) {
        var p = k;
        var best = abs(m[6u * k + k]);
        for (var r = k + 1u; r < 6u; r++) {
            let v = abs(m[6u * r + k]);
            if (v > best) {
                best = v;
                p = r;
            }
        }
        if (!(best > 0.0)) {
            return 0.0;
        }
        if (p != k) {
            for (var c = k; c < 6u; c++) {
                let t = m[6u * k + c];
                m[6u * k + c] = m[6u * p + c];
                m[6u * p + c] = t;
            }
            det = -det;
        }
        let piv = m[6u * k + k];
        det = det * piv;
        for (var r = k + 1u; r < 6u; r++) {
            let f = m[6u * r + k] / piv;
            for (var c = k + 1u; c < 6u; c++) {
                m[6u * r + c] = m[6u * r + c] - f * m[6u * k + c];
            }
        }
    }
    return det;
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
    var frob2: real = 0.0;
    var cos_low = false;
    var cos_ok = true;
    let len = d.platform_length;
    let inv_len = 1.0 / len;
    for (var i = 0u; i < 6u; i++) {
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
        let disc = ad * ad - dot(dd, dd) + l * l;
        if (!(disc >= 0.0)) {
            out.status = STATUS_UNREACHABLE;
            out.excess = 0.0;
            out.in_stroke = false;
            return out;
        }
        let lambda = ad - sqrt(disc);
        out.lambda[i] = lambda;
        out.b[i] = b;
        let n = (dd - lambda * a) / l;
        let c = dot(a, n);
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
        frob2 = frob2 + dot(n, n) + dot(m, m);
        let ac = abs(c);
        cos_low = cos_low || !(ac >= COS_SINGULAR);
        cos_ok = cos_ok && ac >= COS_REGULAR;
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
