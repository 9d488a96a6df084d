// Neumaier's compensated step, shared by the Monte Carlo merge and the full sweep's reduction:
// (hi, lo) + v, with the rounding error of hi + v added to lo.
fn neumaier(hl: vec2<real>, v: real) -> vec2<real> {
    let s = hl.x + v;
    if (abs(hl.x) >= abs(v)) {
        return vec2<real>(s, hl.y + ((hl.x - s) + v));
    }
    return vec2<real>(s, hl.y + ((v - s) + hl.x));
}
