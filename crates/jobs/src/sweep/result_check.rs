//! The invariants of a full sweep's result or checkpoint ([`FullResult`]), checked whenever one
//! is read back (resume, merge): a hand-edited or corrupted file is refused with the invariant
//! it breaks, never used.

use super::args::check_full_levels;
use super::full::level_mean;
use super::full::FullResult;
use super::grid::decode_index;
use hsm_model::constraints::ConstraintKind;
use hsm_model::design::Var;
use hsm_model::exact_sum::ExactSum;

/// The format (version) every result and checkpoint of this program carries.
pub const FORMAT: &str = "hsm-gpu sweep full 1";

/// Designs in the first `done` chunks of `r`'s shard.
fn designs_done(r: &FullResult, done: u64) -> u64 {
    let total = r.designs_total;
    let mut n = done.saturating_mul(r.chunk);
    if done > 0 {
        let last = r.shard.chunk(done - 1);
        let end = (last + 1).saturating_mul(r.chunk);
        if end > total {
            n -= end - total;
        }
    }
    n
}

/// Check every invariant of `r`; the error says which one it breaks.
pub fn check_result(r: &FullResult) -> Result<(), String> {
    let fail = |m: String| Err(m);
    if r.format != FORMAT {
        return fail(format!(
            "unknown format `{}` (this program reads `{FORMAT}`)",
            r.format
        ));
    }
    let total = check_full_levels(r.grid).map_err(|e| format!("grid: {e}"))?;
    if r.designs_total != total {
        return fail(format!(
            "designs_total {} is not grid^6 = {total}",
            r.designs_total
        ));
    }
    if r.chunk == 0 {
        return fail("chunk must be at least 1".into());
    }
    if r.chunks_total != total.div_ceil(r.chunk) {
        return fail(format!(
            "chunks_total {} is not designs_total / chunk = {}",
            r.chunks_total,
            total.div_ceil(r.chunk)
        ));
    }
    let s = r.shard;
    if s.count == 0 || s.index == 0 || s.index > s.count {
        return fail(format!("shard {s} is not i/n with 1 <= i <= n"));
    }
    let shard_chunks = s.chunks(r.chunks_total);
    if r.shard_chunks != shard_chunks {
        return fail(format!(
            "shard_chunks {} is not the {shard_chunks} chunks of shard {s}",
            r.shard_chunks
        ));
    }
    if r.chunks_done > shard_chunks {
        return fail(format!(
            "chunks_done {} exceeds the shard's {shard_chunks} chunks",
            r.chunks_done
        ));
    }
    if r.complete != (r.chunks_done == shard_chunks) {
        return fail(format!(
            "complete is {} with {} of {shard_chunks} chunks done",
            r.complete, r.chunks_done
        ));
    }
    let evaluated = designs_done(r, r.chunks_done);
    if r.evaluated != evaluated {
        return fail(format!(
            "evaluated {} is not the {evaluated} designs of the {} chunks done",
            r.evaluated, r.chunks_done
        ));
    }
    if r.feasible > r.evaluated {
        return fail(format!(
            "feasible {} exceeds evaluated {}",
            r.feasible, r.evaluated
        ));
    }
    for (name, &count) in &r.violations {
        if ConstraintKind::from_name(name).is_none() {
            return fail(format!("unknown constraint `{name}` in violations"));
        }
        if count > r.evaluated - r.feasible {
            return fail(format!(
                "{count} designs violate `{name}`, but only {} of {} are infeasible",
                r.evaluated - r.feasible,
                r.evaluated
            ));
        }
    }
    // the best designs: as many as kept, sorted, inside the grid, finite
    let kept = (r.top_k as u64).min(r.feasible);
    if r.best.len() as u64 != kept {
        return fail(format!(
            "best lists {} designs, expected min(top_k {}, feasible {}) = {kept}",
            r.best.len(),
            r.top_k,
            r.feasible
        ));
    }
    for (k, t) in r.best.iter().enumerate() {
        if !(t.geaf.is_finite() && t.geaf > 0.0) {
            return fail(format!("best design {} has GEAF {}", t.index, t.geaf));
        }
        if t.index >= total {
            return fail(format!(
                "best design index {} is outside the grid of {total}",
                t.index
            ));
        }
        if t.levels != decode_index(t.index, r.grid) {
            return fail(format!(
                "best design {} has levels {:?}, its index says {:?}",
                t.index,
                t.levels,
                decode_index(t.index, r.grid)
            ));
        }
        if k > 0 {
            let p = &r.best[k - 1];
            if (p.geaf, p.index) >= (t.geaf, t.index) {
                return fail(format!(
                    "best designs are not sorted by GEAF (then index) at position {}",
                    k + 1
                ));
            }
        }
    }
    // the marginals: six variables, grid levels each, counts adding up
    if r.marginals.len() != 6 {
        return fail("marginals must list the six variables".into());
    }
    let least = r.best.first().map(|t| t.geaf);
    for (v, m) in r.marginals.iter().enumerate() {
        let var = Var::ALL[v].name();
        if m.var != var || m.levels.len() != r.grid {
            return fail(format!("marginals of `{}` do not match the grid", m.var));
        }
        let (mut evaluated, mut feasible) = (0u64, 0u64);
        let mut min = f64::INFINITY;
        for (l, st) in m.levels.iter().enumerate() {
            let at = || format!("marginals of `{var}` level {l}");
            if st.level != l {
                return fail(format!("{}: level number {}", at(), st.level));
            }
            if st.feasible > st.evaluated {
                return fail(format!(
                    "{}: feasible {} exceeds evaluated {}",
                    at(),
                    st.feasible,
                    st.evaluated
                ));
            }
            evaluated += st.evaluated;
            feasible += st.feasible;
            let sum = ExactSum::from_hex(&st.sum_geaf_exact)
                .ok_or_else(|| format!("bad exact sum of `{var}` level {l}"))?;
            match (st.feasible, st.min_geaf, st.mean_geaf) {
                (0, None, None) => {}
                (n, Some(lo), Some(mean)) if n > 0 => {
                    if !(lo.is_finite() && lo > 0.0) {
                        return fail(format!("{}: min_geaf {lo}", at()));
                    }
                    // The sum may fall below n x min only by the rounding of device partial
                    // sums (f32: about 1e-7 each); the mean is then raised to the minimum.
                    let raw = sum.to_f64() / n as f64;
                    if mean != level_mean(&sum, n, lo) || raw < lo * (1.0 - 1e-5) {
                        return fail(format!(
                            "{}: mean_geaf {mean} does not match its exact sum over {n} \
                             designs (or lies below min_geaf {lo})",
                            at()
                        ));
                    }
                    min = min.min(lo);
                }
                _ => {
                    return fail(format!(
                        "{}: min_geaf and mean_geaf must be given exactly when feasible > 0",
                        at()
                    ))
                }
            }
        }
        if evaluated != r.evaluated || feasible != r.feasible {
            return fail(format!(
                "marginals of `{var}` count {evaluated} evaluated and {feasible} feasible, \
                 the result {} and {}",
                r.evaluated, r.feasible
            ));
        }
        match least {
            Some(g) if g != min => {
                return fail(format!(
                    "best GEAF {g} is not the least GEAF {min} of the marginals of `{var}`"
                ))
            }
            None if min.is_finite() && r.top_k > 0 => {
                return fail(format!("no best design, but `{var}` has feasible levels"))
            }
            _ => {}
        }
        for t in &r.best {
            let st = &m.levels[t.levels[v]];
            if st.min_geaf.is_none_or(|lo| lo > t.geaf) {
                return fail(format!(
                    "best design {} (GEAF {}) is not counted in the marginals of `{var}` \
                     level {}",
                    t.index, t.geaf, t.levels[v]
                ));
            }
        }
    }
    Ok(())
}
