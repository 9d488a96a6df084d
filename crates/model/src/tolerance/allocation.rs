//! The cost-optimal tolerance allocation: minimise `sum_s c_s / t_s` subject to the target at
//! every region pose p and component k, as a conic program for Clarabel.
//!
//! Scaling: the variables are y_s = t_s / r_s, with r the design's budget scaled uniformly to
//! just meet the target (so the optimum has y ~ 1), and the cost is divided by the cost of r
//! (so it is ~ 1). Then, with x = (y, u):
//! * epigraph u_s >= c'_s / y_s: u_s y_s >= c'_s <=> ||(2 sqrt(c'_s), u_s - y_s)|| <= u_s + y_s,
//!   a 3-dimensional second-order cone per source;
//! * RSS: 3 sqrt(sum_s w_pks r_s^2 y_s^2) / T_k <= 1, a cone of dimension n + 1 per (p, k);
//! * worst case: sum_s a_pks r_s y_s / T_k <= 1, a linear row per (p, k);
//! * limits: lo_s / r_s <= y_s <= hi_s / r_s.
//!
//! A (p, k) whose coefficient vector is dominated entry-wise by another's is implied by it and is
//! left out before solving; the optimum and its certificate are those of the full problem (the
//! dual of the reduced problem is a dual of the full one with zero multipliers on the rest).
//! The certificate is recomputed here from Clarabel's primal and dual vectors: the gap between
//! the cost of the returned tolerances and the dual objective -b^T z, and the dual residual
//! ||A^T z + q||.

use super::{Mode, Sensitivities, Source, Target, ToleranceError, COMPONENTS, COMPONENT_UNITS};
use crate::design::Problem;
use crate::math::Real;
use crate::montecarlo::region_error_matrices;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

/// What to allocate: one entry per source in every vector.
#[derive(Debug, Clone, PartialEq)]
pub struct AllocationSpec {
    pub mode: Mode,
    pub target: Target,
    /// Cost coefficients c_s (cost = sum c_s / t_s, t in um).
    pub cost: Vec<Real>,
    /// Process limits [lo, hi] (um); hi may be infinite.
    pub limits: Vec<[Real; 2]>,
    /// The design's tolerances (its budget), for the uniform-scaling comparison.
    pub reference: Vec<Real>,
    /// Leave out dominated (pose, component) constraints before solving (exact).
    pub prune: bool,
}

impl AllocationSpec {
    /// The allocation problem of a design file: `[cost]`, `[tolerance_limits]` and `[budget]`.
    pub fn of_problem(p: &Problem, sens: &Sensitivities, target: Target, mode: Mode) -> Self {
        AllocationSpec {
            mode,
            target,
            cost: sens
                .sources
                .iter()
                .map(|s| p.cost.of(s.group) * s.cost_weight())
                .collect(),
            limits: sens
                .sources
                .iter()
                .map(|s| p.tolerance_limits.of(s.group))
                .collect(),
            reference: sens.tolerances_of(&p.budget),
            prune: true,
        }
    }
}

/// A (pose, component) constraint that holds with equality at the optimum.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Active {
    /// Region pose index.
    pub pose: usize,
    /// Pose component 0..5 (x, y, z, theta_x, theta_y, theta_z).
    pub component: usize,
    /// 3 sigma (or bound) there, um or deg.
    pub value: Real,
    /// Its Lagrange multiplier in cost units: the cost saved per unit of relative loosening of
    /// this one constraint (0 for a constraint left out as dominated).
    pub multiplier: Real,
}

/// The optimal allocation and what it is compared with.
#[derive(Debug, Clone, PartialEq)]
pub struct Allocation {
    pub sources: Vec<Source>,
    pub mode: Mode,
    pub target: Target,
    /// Optimal tolerances, um.
    pub tolerances: Vec<Real>,
    /// sum c_s / t_s.
    pub cost: Real,
    /// Per component, the maximum over poses of the constrained measure (3 sigma or bound).
    pub achieved: [Real; 6],
    /// Per component, the maximum over poses of 3 sigma (RSS), whatever the mode.
    pub three_sigma: [Real; 6],
    /// The factor of the design's budget that just meets the target.
    pub uniform_scale: Real,
    /// The cost of that scaled budget (infinite when a budget entry is 0).
    pub uniform_cost: Real,
    /// 1 - cost / uniform_cost.
    pub cost_reduction: Real,
    /// Whether the scaled budget respects the tolerance limits.
    pub uniform_within_limits: bool,
    /// |cost - dual objective| (cost units): the certificate of global optimality.
    pub duality_gap: Real,
    /// max |A^T z + q| of the dual vector (scaled problem).
    pub dual_residual: Real,
    /// Constraints that hold with equality (relative slack below 1e-6).
    pub active: Vec<Active>,
    /// (pose, component) constraints given to the solver after pruning.
    pub constraints: usize,
    /// Interior-point iterations.
    pub iterations: u32,
}

/// Relative slack below which a constraint counts as active.
pub const ACTIVE_SLACK: Real = 1e-6;

/// Keep the rows of `rows` (each of length n) not dominated entry-wise by another kept row.
/// Returns the indices kept.
fn undominated(rows: &[Vec<Real>]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..rows.len()).collect();
    let sum = |i: usize| rows[i].iter().sum::<Real>();
    order.sort_by(|&a, &b| sum(b).total_cmp(&sum(a)).then(a.cmp(&b)));
    let mut kept: Vec<usize> = Vec::new();
    for i in order {
        if rows[i].iter().all(|&v| v == 0.0) {
            continue;
        }
        let dominated = kept
            .iter()
            .any(|&j| rows[j].iter().zip(&rows[i]).all(|(a, b)| a >= b));
        if !dominated {
            kept.push(i);
        }
    }
    kept.sort_unstable();
    kept
}

/// Solve the allocation problem on precomputed sensitivities.
///
/// No tolerance exceeds the budget's error-size limit ([`crate::design::MAX_ERROR_UM`]): an
/// allocation is written as a budget, which must load again. An optimum above it (a very loose
/// target) is solved again with that limit as every source's upper limit.
pub fn allocate(sens: &Sensitivities, spec: &AllocationSpec) -> Result<Allocation, ToleranceError> {
    let cap = crate::design::MAX_ERROR_UM;
    let a = allocate_within(sens, spec)?;
    if a.tolerances.iter().all(|&t| t <= cap) {
        return Ok(a);
    }
    let capped = AllocationSpec {
        limits: spec
            .limits
            .iter()
            .map(|&[lo, hi]| [lo, hi.min(cap)])
            .collect(),
        ..spec.clone()
    };
    allocate_within(sens, &capped)
}

/// [`allocate`] within the spec's limits as given.
fn allocate_within(
    sens: &Sensitivities,
    spec: &AllocationSpec,
) -> Result<Allocation, ToleranceError> {
    let n = sens.n();
    assert!(
        spec.cost.len() == n && spec.limits.len() == n && spec.reference.len() == n,
        "an allocation spec needs one entry per source"
    );
    let mode = spec.mode;
    let target = spec.target;

    // A source no row sees has no finite optimum unless it is capped.
    for s in 0..n {
        let seen = (0..sens.poses).any(|p| (0..6).any(|k| sens.row(mode, p, k)[s] > 0.0));
        if !seen && !spec.limits[s][1].is_finite() {
            return Err(ToleranceError::Unbounded {
                source_name: sens.sources[s].label(),
            });
        }
    }

    // Feasibility: both measures grow with every t, so the target is reachable iff the lower
    // limits meet it.
    let lo: Vec<Real> = spec.limits.iter().map(|l| l[0]).collect();
    for (k, (achieved, pose)) in sens.worst_over_poses(mode, &lo).into_iter().enumerate() {
        if achieved > target.0[k] {
            return Err(ToleranceError::Infeasible {
                component: COMPONENTS[k],
                unit: COMPONENT_UNITS[k],
                target: target.0[k],
                achieved,
                pose,
            });
        }
    }

    // Reference tolerances r: the budget (zeros replaced by its largest entry, or 1 um),
    // scaled to just meet the target, then kept inside the limits.
    let fill = spec.reference.iter().copied().fold(0.0, Real::max);
    let fill = if fill > 0.0 { fill } else { 1.0 };
    let base: Vec<Real> = spec
        .reference
        .iter()
        .map(|&v| if v > 0.0 { v } else { fill })
        .collect();
    let (scale, _) = sens.uniform_scale(mode, &base, &target);
    let r: Vec<Real> = base
        .iter()
        .zip(&spec.limits)
        .map(|(&b, l)| {
            let v = if scale.is_finite() { b * scale } else { b };
            v.max(l[0]).min(l[1])
        })
        .map(|v| v.max(1e-12))
        .collect();
    let c_ref: Real = spec.cost.iter().zip(&r).map(|(c, r)| c / r).sum();
    let c_hat: Vec<Real> = spec
        .cost
        .iter()
        .zip(&r)
        .map(|(c, r)| c / r / c_ref)
        .collect();

    // Constraint coefficient rows (scaled): RSS 3 sqrt(w) r / T, worst a r / T.
    let mut rows: Vec<Vec<Real>> = Vec::with_capacity(sens.poses * 6);
    let mut where_: Vec<(usize, usize)> = Vec::with_capacity(sens.poses * 6);
    for p in 0..sens.poses {
        for k in 0..6 {
            let w = sens.row(mode, p, k);
            let row: Vec<Real> = match mode {
                Mode::Rss => w
                    .iter()
                    .zip(&r)
                    .map(|(w, r)| 3.0 * w.sqrt() * r / target.0[k])
                    .collect(),
                Mode::Worst => w.iter().zip(&r).map(|(a, r)| a * r / target.0[k]).collect(),
            };
            rows.push(row);
            where_.push((p, k));
        }
    }
    let kept: Vec<usize> = if spec.prune {
        undominated(&rows)
    } else {
        (0..rows.len())
            .filter(|&i| rows[i].iter().any(|&v| v > 0.0))
            .collect()
    };

    // Assemble A x + s = b, s in K; x = (y_0..y_n-1, u_0..u_n-1).
    let (mut ii, mut jj, mut vv) = (Vec::new(), Vec::new(), Vec::new());
    let mut b: Vec<Real> = Vec::new();
    let mut cones: Vec<SupportedConeT<Real>> = Vec::new();
    let mut push = |i: usize, j: usize, v: Real| {
        ii.push(i);
        jj.push(j);
        vv.push(v);
    };
    let mut m = 0;
    // Nonnegative block: limits, then worst-case rows.
    let nonneg_start = m;
    for (s, (&[l, h], &rs)) in spec.limits.iter().zip(&r).enumerate() {
        if l > 0.0 {
            push(m, s, -1.0);
            b.push(-l / rs);
            m += 1;
        }
        if h.is_finite() {
            push(m, s, 1.0);
            b.push(h / rs);
            m += 1;
        }
    }
    let mut row_of_kept: Vec<usize> = Vec::with_capacity(kept.len());
    if mode == Mode::Worst {
        for &i in &kept {
            row_of_kept.push(m);
            for (s, &a) in rows[i].iter().enumerate() {
                if a != 0.0 {
                    push(m, s, a);
                }
            }
            b.push(1.0);
            m += 1;
        }
    }
    if m > nonneg_start {
        cones.push(SupportedConeT::NonnegativeConeT(m - nonneg_start));
    }
    // Epigraph cones.
    for (s, ch) in c_hat.iter().enumerate() {
        push(m, s, -1.0);
        push(m, n + s, -1.0);
        push(m + 2, s, 1.0);
        push(m + 2, n + s, -1.0);
        b.extend([0.0, 2.0 * ch.sqrt(), 0.0]);
        cones.push(SupportedConeT::SecondOrderConeT(3));
        m += 3;
    }
    // RSS cones.
    if mode == Mode::Rss {
        for &i in &kept {
            row_of_kept.push(m);
            b.push(1.0);
            for (s, &a) in rows[i].iter().enumerate() {
                if a != 0.0 {
                    push(m + 1 + s, s, -a);
                }
                b.push(0.0);
            }
            cones.push(SupportedConeT::SecondOrderConeT(n + 1));
            m += n + 1;
        }
    }
    let a_mat = CscMatrix::new_from_triplets(m, 2 * n, ii.clone(), jj.clone(), vv.clone());
    let p_mat = CscMatrix::<Real>::zeros((2 * n, 2 * n));
    let q: Vec<Real> = (0..2 * n).map(|j| if j < n { 0.0 } else { 1.0 }).collect();
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(1e-11)
        .tol_gap_rel(1e-11)
        .tol_feas(1e-10)
        .max_iter(200)
        .build()
        .expect("valid Clarabel settings");
    let mut solver = DefaultSolver::new(&p_mat, &q, &a_mat, &b, &cones, settings).map_err(|e| {
        ToleranceError::Solver {
            status: e.to_string(),
            target: target.0,
        }
    })?;
    solver.solve();
    let sol = &solver.solution;
    if !matches!(
        sol.status,
        SolverStatus::Solved | SolverStatus::AlmostSolved
    ) {
        return Err(ToleranceError::Solver {
            status: format!("{:?}", sol.status),
            target: target.0,
        });
    }

    // Tolerances: inside the limits, then scaled down by the (tiny) constraint violation an
    // interior-point solution may carry, so the reported allocation meets the target exactly.
    let mut t: Vec<Real> = (0..n)
        .map(|s| (sol.x[s] * r[s]).clamp(spec.limits[s][0], spec.limits[s][1]))
        .collect();
    let over = sens
        .worst_over_poses(mode, &t)
        .iter()
        .enumerate()
        .map(|(k, w)| w.0 / target.0[k])
        .fold(1.0, Real::max);
    if over > 1.0 {
        for (ts, l) in t.iter_mut().zip(&spec.limits) {
            *ts = (*ts / over).max(l[0]);
        }
    }
    let cost: Real = spec.cost.iter().zip(&t).map(|(c, t)| c / t).sum();

    // Certificate from the dual vector z: dual objective -b^T z; dual residual A^T z + q.
    let dual_obj: Real = -b.iter().zip(&sol.z).map(|(b, z)| b * z).sum::<Real>();
    let mut at_z = q.clone();
    for ((&i, &j), &v) in ii.iter().zip(&jj).zip(&vv) {
        at_z[j] += v * sol.z[i];
    }
    let dual_residual = at_z.iter().map(|v| v.abs()).fold(0.0, Real::max);
    let duality_gap = (cost - dual_obj * c_ref).abs();

    // Active constraints with their multipliers.
    let mut multiplier = vec![0.0; rows.len()];
    for (idx, &i) in kept.iter().enumerate() {
        multiplier[i] = sol.z[row_of_kept[idx]] * c_ref;
    }
    let mut active = Vec::new();
    for (i, &(p, k)) in where_.iter().enumerate() {
        let value = sens.measure(mode, p, k, &t);
        if value >= target.0[k] * (1.0 - ACTIVE_SLACK) {
            active.push(Active {
                pose: p,
                component: k,
                value,
                multiplier: multiplier[i],
            });
        }
    }

    let achieved = sens.worst_over_poses(mode, &t).map(|w| w.0);
    let three_sigma = sens.worst_over_poses(Mode::Rss, &t).map(|w| w.0);
    let (uniform_scale, _) = sens.uniform_scale(mode, &spec.reference, &target);
    let uniform: Vec<Real> = spec.reference.iter().map(|v| v * uniform_scale).collect();
    let uniform_cost: Real = spec.cost.iter().zip(&uniform).map(|(c, t)| c / t).sum();
    let uniform_within_limits = uniform
        .iter()
        .zip(&spec.limits)
        .all(|(t, l)| *t >= l[0] && *t <= l[1]);
    Ok(Allocation {
        sources: sens.sources.clone(),
        mode,
        target,
        tolerances: t,
        cost,
        achieved,
        three_sigma,
        uniform_scale,
        uniform_cost,
        cost_reduction: 1.0 - cost / uniform_cost,
        uniform_within_limits,
        duality_gap,
        dual_residual,
        active,
        constraints: kept.len(),
        iterations: sol.iterations,
    })
}

/// The allocation of a design file's problem (its region, budget, `[cost]` and
/// `[tolerance_limits]`), with the sensitivities it was computed from.
pub fn allocate_problem(
    problem: &Problem,
    target: Target,
    mode: Mode,
    per_chain: bool,
) -> Result<(Sensitivities, Allocation), ToleranceError> {
    let es = region_error_matrices(problem)?;
    let sens = Sensitivities::from_error_matrices(&es, per_chain);
    let spec = AllocationSpec::of_problem(problem, &sens, target, mode);
    let a = allocate(&sens, &spec)?;
    Ok((sens, a))
}

/// The optimal per-group tolerance cost of a design (for a design-for-cost search): region
/// error matrices, sensitivities and the conic program, a few milliseconds per call.
pub fn allocation_cost(
    problem: &Problem,
    target: &Target,
    mode: Mode,
) -> Result<Real, ToleranceError> {
    allocate_problem(problem, *target, mode, false).map(|(_, a)| a.cost)
}
