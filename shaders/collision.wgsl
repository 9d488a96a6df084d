// The collision rules of MODEL.md (src/collision.rs): the exact distance between two segments,
// and the link-interference clearances of one pose (each link against every other chain's rail
// and every other link).

// Distance between segments p0-p1 and q0-q1: closest points of the two lines, clamped to the
// segments with the parameter of the other recomputed (Ericson, Real-Time Collision Detection,
// 5.1.9). Exact for parallel, crossing and zero-length segments.
fn segment_distance(p0: vec3<real>, p1: vec3<real>, q0: vec3<real>, q1: vec3<real>) -> real {
    let d1 = p1 - p0;
    let d2 = q1 - q0;
    let r = p0 - q0;
    let a = dot(d1, d1);
    let e = dot(d2, d2);
    let f = dot(d2, r);
    var s: real = 0.0;
    var t: real = 0.0;
    if (a <= 0.0 && e <= 0.0) {
        return length(r);
    }
    if (a <= 0.0) {
        t = clamp(f / e, 0.0, 1.0);
    } else {
        let c = dot(d1, r);
        if (e <= 0.0) {
            s = clamp(-c / a, 0.0, 1.0);
        } else {
            let b = dot(d1, d2);
            let denom = a * e - b * b;
            if (denom > 0.0) {
                s = clamp((b * f - c * e) / denom, 0.0, 1.0);
            }
            t = (b * s + f) / e;
            if (t < 0.0) {
                t = 0.0;
                s = clamp(-c / a, 0.0, 1.0);
            } else if (t > 1.0) {
                t = 1.0;
                s = clamp((b - c) / a, 0.0, 1.0);
            }
        }
    }
    return length((p0 + s * d1) - (q0 + t * d2));
}
