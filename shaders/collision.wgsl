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

// The link-interference clearances of one pose (src/collision.rs link_clearance_flat): each link
// A_i -> B_i (A_i = A_i,0 + lambda_i a_i) against the other chains' rails A_j,0 -> A_j,0 +
// lambda_max a_j and against the other links, smallest of each with its chains. Pairs are taken
// in the reference's order (i, then j ascending; a strictly smaller distance replaces), so ties
// name the same chains.
struct LinkClear {
    rail: real,
    rail_first: u32,
    rail_second: u32,
    link: real,
    link_first: u32,
    link_second: u32,
}

fn link_clearance(d: Design, lambda: array<real, CHAINS>, b: array<vec3<real>, CHAINS>) -> LinkClear {
    var out: LinkClear;
    out.rail = CLEARANCE_NONE;
    out.rail_first = 0u;
    out.rail_second = 0u;
    out.link = CLEARANCE_NONE;
    out.link_first = 0u;
    out.link_second = 0u;
    var slider: array<vec3<real>, CHAINS>;
    var a0: array<vec3<real>, CHAINS>;
    var rail_end: array<vec3<real>, CHAINS>;
    for (var i = 0u; i < CHAINS; i++) {
        a0[i] = v3(d.a0, i);
        let a = v3(d.a, i);
        slider[i] = a0[i] + lambda[i] * a;
        rail_end[i] = a0[i] + d.lambda_max * a;
    }
    for (var i = 0u; i < CHAINS; i++) {
        for (var j = 0u; j < CHAINS; j++) {
            if (j != i) {
                let dist = segment_distance(slider[i], b[i], a0[j], rail_end[j]);
                if (dist < out.rail) {
                    out.rail = dist;
                    out.rail_first = i;
                    out.rail_second = j;
                }
            }
        }
        for (var j = i + 1u; j < CHAINS; j++) {
            let dist = segment_distance(slider[i], b[i], slider[j], b[j]);
            if (dist < out.link) {
                out.link = dist;
                out.link_first = i;
                out.link_second = j;
            }
        }
    }
    return out;
}
