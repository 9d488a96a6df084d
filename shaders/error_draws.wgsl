// The 48 errors of one Monte Carlo trial (Table 2), drawn by Philox in the draw order of
// src/montecarlo.rs: shared by the linear (montecarlo.wgsl) and the exact (exact.wgsl) Monte
// Carlo, which both declare `eps` ([trial in chunk][ERROR_SOURCES], um, in the column order of E).

struct Stream {
    key: vec2<u32>,
    counter: vec4<u32>,
    words: vec4<u32>,
    next: u32,
}

fn next_unit(s: ptr<function, Stream>) -> f32 {
    if ((*s).next == 4u) {
        (*s).words = philox4x32_10((*s).counter, (*s).key);
        (*s).counter.z += 1u;
        (*s).next = 0u;
    }
    let w = (*s).words[(*s).next];
    (*s).next += 1u;
    return unit_f32(w);
}

const TWO_PI: f32 = 6.283185307179586;

fn ball(s: ptr<function, Stream>, r: f32) -> vec3<f32> {
    let u_r = next_unit(s);
    let u_z = next_unit(s);
    let u_phi = next_unit(s);
    let rho = r * pow(u_r, 1.0 / 3.0);
    let z = 2.0 * u_z - 1.0;
    let sz = sqrt(max(1.0 - z * z, 0.0));
    let phi = TWO_PI * u_phi;
    return vec3<f32>(rho * sz * cos(phi), rho * sz * sin(phi), rho * z);
}

// Writes trial (t_lo, t_hi)'s errors at eps[o ..] (zeros where the trial is not `valid`, i.e.
// beyond the trial count), with the budget's sizes (um).
fn draw_trial(
    o: u32,
    valid: bool,
    key: vec2<u32>,
    t_lo: u32,
    t_hi: u32,
    actuator: f32,
    link: f32,
    platform_joint: f32,
    base_joint: f32,
    rail_alignment: f32,
) {
    if (!valid) {
        for (var k = 0u; k < ERROR_SOURCES; k++) {
            eps[o + k] = 0.0;
        }
        return;
    }
    var s: Stream;
    s.key = key;
    s.counter = vec4<u32>(t_lo, t_hi, 0u, 0u);
    s.next = 4u;
    for (var i = 0u; i < CHAINS; i++) {
        eps[o + COL_ACTUATOR + i] = actuator * (2.0 * next_unit(&s) - 1.0);
    }
    for (var i = 0u; i < CHAINS; i++) {
        eps[o + COL_LINK + i] = link * (2.0 * next_unit(&s) - 1.0);
    }
    for (var i = 0u; i < CHAINS; i++) {
        let p = ball(&s, platform_joint);
        let c = o + COL_PLATFORM_JOINT + 3u * i;
        eps[c] = p.x;
        eps[c + 1u] = p.y;
        eps[c + 2u] = p.z;
    }
    var base: array<vec3<f32>, CHAINS>;
    for (var i = 0u; i < CHAINS; i++) {
        base[i] = ball(&s, base_joint);
    }
    for (var i = 0u; i < CHAINS; i++) {
        let p = base[i] + ball(&s, rail_alignment);
        let c = o + COL_BASE_JOINT + 3u * i;
        eps[c] = p.x;
        eps[c + 1u] = p.y;
        eps[c + 2u] = p.z;
    }
}
