//! `tolerance`: the contributions and the allocation of a problem ([`Analysis`]), the Monte Carlo
//! check of an allocation ([`monte_carlo_check`]) and the `--json` object ([`report_json`]).

use super::{engine_json, num};
use hsm_engines::backend::Selection;
use hsm_model::design::Problem;
use hsm_model::error::{AnalysisError, EngineError};
use hsm_model::error_groups::ErrorGroup;
use hsm_model::math::Mat6x48;
use hsm_model::montecarlo::region_error_matrices;
use hsm_model::tolerance::allocation::AllocationSpec;
use hsm_model::tolerance::check::{self, relative_standard_error};
use hsm_model::tolerance::sensitivity::budget_from;
use hsm_model::tolerance::tradeoff::{factors, tradeoff, TradeoffPoint};
use hsm_model::tolerance::{
    allocate, contributions, Allocation, Contributions, Mode, Sensitivities, Target,
    ToleranceError, COMPONENTS,
};
use serde_json::{json, Map, Value};
use std::borrow::Borrow;

/// What the tolerance report is built from: the error matrices of the problem's region poses,
/// their sensitivities (per group, or per chain and group) and the groups' contributions under
/// the problem's budget.
pub struct Analysis {
    pub error_matrices: Vec<Mat6x48>,
    pub sensitivities: Sensitivities,
    pub contributions: Contributions,
}

impl Analysis {
    /// The analysis of `p` (an error when some region pose has no error matrix).
    pub fn new(p: &Problem, per_chain: bool) -> Result<Analysis, AnalysisError> {
        let error_matrices = region_error_matrices(p)?;
        let sensitivities = Sensitivities::from_error_matrices(&error_matrices, per_chain);
        let contributions = contributions(&sensitivities, &p.budget);
        Ok(Analysis {
            error_matrices,
            sensitivities,
            contributions,
        })
    }

    /// The cost-optimal tolerances that meet `target` under `p`'s cost and tolerance limits,
    /// and the trade-off curve of the optimal cost against the target (13 factors).
    pub fn allocate(
        &self,
        p: &Problem,
        target: Target,
        mode: Mode,
    ) -> Result<(Allocation, Vec<TradeoffPoint>), ToleranceError> {
        let sens = &self.sensitivities;
        let spec = AllocationSpec::of_problem(p, sens, target, mode);
        let al = allocate(sens, &spec)?;
        let curve = tradeoff(sens, &spec, &factors(13))?;
        Ok((al, curve))
    }
}

/// The Monte Carlo check of an allocation: per group through the engine `select` chooses, per
/// chain on the CPU (the engines take one tolerance per group). The `monte_carlo` object of
/// `tolerance --json`, and the measured values the target is judged by (3 sigma in rss mode,
/// the largest |dX| in worst mode).
pub fn monte_carlo_check<S: Borrow<Selection>, E: From<EngineError>>(
    p: &Problem,
    es: &[Mat6x48],
    al: &Allocation,
    per_chain: bool,
    trials: u64,
    seed: u64,
    select: impl FnOnce() -> Result<S, E>,
) -> Result<(Value, [f64; 6]), E> {
    let (three_sigma, max_abs, engine) = if per_chain {
        let r = check::monte_carlo(es, &al.sources, &al.tolerances, seed, trials);
        (
            r.three_sigma,
            r.max_abs,
            json!("cpu (per-chain Monte Carlo)"),
        )
    } else {
        let sel = select()?;
        let sel = sel.borrow();
        let t: [f64; 5] = std::array::from_fn(|g| al.tolerances[g]);
        let q = Problem {
            budget: budget_from(&t),
            ..*p
        };
        let r = sel.engine.montecarlo(&q, trials, seed, &|_| {})?;
        (
            r.three_sigma_mc,
            r.max_abs,
            engine_json(sel)["name"].clone(),
        )
    };
    let rse = relative_standard_error(trials);
    let mode = al.mode;
    let measured = if mode == Mode::Rss {
        three_sigma
    } else {
        max_abs
    };
    let meets = (0..6).all(|k| match mode {
        Mode::Rss => three_sigma[k] <= al.target.0[k] * (1.0 + 4.0 * rse),
        Mode::Worst => max_abs[k] <= al.target.0[k],
    });
    Ok((
        json!({
            "trials": trials,
            "seed": seed,
            "engine": engine,
            "three_sigma_mc": three_sigma,
            "max_abs_mc": max_abs,
            "relative_standard_error": rse,
            "meets_target": meets,
        }),
        measured,
    ))
}

/// group -> 6 shares (summed over chains).
fn shares_json(c: &Contributions, mean: bool) -> Value {
    let mut m = Map::new();
    for g in ErrorGroup::ALL {
        let v: Vec<f64> = (0..6)
            .map(|k| {
                let s = if mean { &c.mean[k] } else { &c.at_worst[k] };
                Contributions::per_group(s, &c.sources)[g.index()]
            })
            .collect();
        m.insert(g.name().into(), json!(v));
    }
    Value::Object(m)
}

/// group -> [chain 1..6] -> 6 shares at the worst pose.
fn shares_per_chain_json(c: &Contributions) -> Value {
    let mut m = Map::new();
    for g in ErrorGroup::ALL {
        let chains: Vec<Vec<f64>> = (0..6)
            .map(|i| {
                (0..6)
                    .map(|k| {
                        c.sources
                            .iter()
                            .zip(&c.at_worst[k])
                            .filter(|(s, _)| s.group == g && s.chain == Some(i))
                            .map(|(_, v)| *v)
                            .sum()
                    })
                    .collect()
            })
            .collect();
        m.insert(g.name().into(), json!(chains));
    }
    Value::Object(m)
}

/// group -> tolerance, or group -> 6 tolerances per chain.
fn allocation_json(a: &Allocation, per_chain: bool) -> Value {
    let mut m = Map::new();
    for g in ErrorGroup::ALL {
        let t: Vec<f64> = a
            .sources
            .iter()
            .zip(&a.tolerances)
            .filter(|(s, _)| s.group == g)
            .map(|(_, t)| *t)
            .collect();
        m.insert(
            g.name().into(),
            if per_chain { json!(t) } else { json!(t[0]) },
        );
    }
    Value::Object(m)
}

/// The `tolerance --json` object: `design` names the design file; the allocation with its
/// trade-off curve and the Monte Carlo check where a target was given.
pub fn report_json(
    design: &str,
    mode: Mode,
    per_chain: bool,
    c: &Contributions,
    alloc: Option<&(Allocation, Vec<TradeoffPoint>)>,
    monte_carlo: Option<&Value>,
) -> Value {
    let mut v = json!({
        "design": design,
        "mode": mode.name(),
        "per_chain": per_chain,
        "contributions": shares_json(c, false),
        "contributions_mean": shares_json(c, true),
        "worst_pose": c.worst_pose,
        "three_sigma": c.three_sigma,
        "units": "x, y, z in um; theta_x, theta_y, theta_z in deg; tolerances in um",
    });
    if per_chain {
        v["contributions_per_chain"] = shares_per_chain_json(c);
    }
    if let Some((al, curve)) = alloc {
        v["target"] = json!(al.target.0);
        v["allocation"] = allocation_json(al, per_chain);
        v["cost"] = num(al.cost);
        v["uniform_scale"] = num(al.uniform_scale);
        v["uniform_cost"] = num(al.uniform_cost);
        v["uniform_within_limits"] = json!(al.uniform_within_limits);
        v["cost_reduction"] = num(al.cost_reduction);
        v["three_sigma_allocated"] = json!(al.three_sigma);
        v["bound_allocated"] = json!(al.achieved);
        v["duality_gap"] = json!(al.duality_gap);
        v["dual_residual"] = json!(al.dual_residual);
        v["active"] = json!(al
            .active
            .iter()
            .map(|c| json!({
                "pose": c.pose,
                "component": COMPONENTS[c.component],
                "value": c.value,
                "multiplier": c.multiplier,
            }))
            .collect::<Vec<_>>());
        v["tradeoff"] = json!(curve
            .iter()
            .map(|t| json!({
                "factor": t.factor,
                "cost": t.cost,
                "uniform_cost": num(t.uniform_cost),
            }))
            .collect::<Vec<_>>());
        if let Some(m) = monte_carlo {
            v["monte_carlo"] = m.clone();
        }
    }
    v
}
