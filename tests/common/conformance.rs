//! The conformance suite: one set of checks written over `&dyn Engine`, each engine's results
//! against the f64 reference path with the tolerance profile of its precision. Instantiated for
//! every engine by `tests/conformance.rs` (the reference itself, each fast-CPU kernel build, GPU
//! f32 and f64).

use super::*;
use hsm_engines::engine::{assess_reference, Assessment, EafValue, Engine, ReferenceEngine};
use hsm_model::accuracy::{eaf_determinant, EafMethod, PoseStatus};
use hsm_model::collision::region_link_clearance;
use hsm_model::design::{Design, Problem};
use hsm_model::error_model::{BOUND_MARGIN, KAPPA_SINGULAR};
use hsm_model::geometry::Geometry;
use hsm_model::kinematics::Pose;
use hsm_model::math::Vec3;
use hsm_model::montecarlo;
use rayon::prelude::*;
use std::time::Instant;

/// Tolerances of an engine's precision.
#[derive(Debug, Clone, Copy)]
pub struct Tol {
    /// EAF / GEAF relative error.
    pub rel: f64,
    /// Fraction of reachable pairs that must be within `rel`.
    pub within: f64,
    /// A pair beyond `rel` must have a condition number (`Boundary::kappa`) at least this.
    pub near_singular: f64,
    /// Status may differ when |disc| / l^2 is below this ...
    pub disc: f64,
    /// ... or a slider is within this of 0 or lambda_max (mm) ...
    pub stroke: f64,
    /// ... or the condition number of the scaled G is at least this ...
    pub kappa: f64,
    /// ... or min |c_i| is below this.
    pub min_c: f64,
    /// Stroke excess (mm).
    pub excess: f64,
    /// The link-interference verdict may differ when the f64 region link clearance is within
    /// this of its limit (mm).
    pub clearance: f64,
}

/// f32 GPU. Singularity: the device calls a pose regular only where its bound gives kappa <=
/// KAPPA_SINGULAR / 2 (and min |c_i| >= 1e-5), and hands every other pose to the host's f64
/// reference path, so its verdict can differ from the reference only where the f32 rounding
/// of G (relative ~kappa * 1e-7, <= 10 % at kappa 1e6) moves the condition number across the
/// threshold: at kappa >= KAPPA_SINGULAR / 2. EAF: the f32 determinant carries a relative error
/// of about kappa * 1e-7 (times the rounding of the pose), so beyond 1e-3 only where kappa >=
/// 1e3 (measured: see `near_singular`).
pub const F32_TOL: Tol = Tol {
    rel: 1e-3,
    within: 0.999,
    near_singular: 1e3,
    disc: 1e-5,
    stroke: 1e-2,
    kappa: KAPPA_SINGULAR / 2.0,
    min_c: 1e-6,
    excess: 1e-2,
    clearance: 1e-2,
};

/// f64 GPU: the device decides only where the bounds clear the threshold by BOUND_MARGIN, the
/// host's f64 reference path everywhere else, so the verdict can differ only within that
/// margin (rounding of det of order kappa * 1e-16 cannot move a bound by 1 %).
pub const F64_TOL: Tol = Tol {
    rel: 1e-9,
    within: 1.0,
    near_singular: KAPPA_SINGULAR / BOUND_MARGIN,
    disc: 1e-12,
    stroke: 1e-8,
    kappa: KAPPA_SINGULAR / BOUND_MARGIN,
    min_c: 1e-6,
    excess: 1e-8,
    clearance: 1e-6,
};

/// The f64 CPU engines (the reference itself, every fast-CPU kernel build): statuses identical to
/// the reference everywhere (no boundary excuses), values within 1e-10.
pub const EXACT_TOL: Tol = Tol {
    rel: 1e-10,
    within: 1.0,
    // NaN: no condition number is at least it (never excused).
    near_singular: f64::NAN,
    disc: -1.0,
    stroke: -1.0,
    kappa: f64::NAN,
    min_c: -1.0,
    excess: 1e-9,
    clearance: -1.0,
};

pub fn near_boundary(b: &Boundary, t: &Tol) -> bool {
    b.disc <= t.disc || b.stroke <= t.stroke || b.kappa >= t.kappa || b.min_c <= t.min_c
}

pub fn rel_err(got: f64, want: f64) -> f64 {
    (got - want).abs() / want.abs()
}

/// Compare samples with the f64 reference; panics with index, both values and the error.
pub fn compare_samples(
    what: &str,
    designs: &[Design],
    poses: &[Pose],
    got: &[EafValue],
    want: &[EafValue],
    t: &Tol,
) {
    assert_eq!(got.len(), want.len());
    let mut reachable = 0usize;
    let mut within = 0usize;
    let mut status_excused = 0usize;
    let mut worst_ok = 0.0f64;
    let mut beyond: Vec<(usize, f64, Boundary)> = Vec::new();
    for i in 0..got.len() {
        let (g, w) = (got[i], want[i]);
        let (d, p) = (&designs[i], &poses[i]);
        if g.status != w.status {
            let b = boundary(d, p);
            assert!(
                near_boundary(&b, t),
                "{what} #{i}: status {:?} vs reference {:?} away from any boundary ({b:?}); eaf {} vs {}",
                g.status, w.status, g.eaf, w.eaf
            );
            status_excused += 1;
            continue;
        }
        match w.status {
            PoseStatus::Unreachable | PoseStatus::Singular => {
                assert!(
                    g.eaf == f64::INFINITY,
                    "{what} #{i}: {:?} with eaf {}",
                    w.status,
                    g.eaf
                );
            }
            _ => {
                reachable += 1;
                let e = rel_err(g.eaf, w.eaf);
                if e <= t.rel {
                    within += 1;
                    worst_ok = worst_ok.max(e);
                } else {
                    beyond.push((i, e, boundary(d, p)));
                }
            }
        }
    }
    let frac = within as f64 / reachable.max(1) as f64;
    let min_kappa = beyond
        .iter()
        .map(|b| b.2.kappa)
        .fold(f64::INFINITY, f64::min);
    eprintln!(
        "{what}: {} samples, {reachable} reachable with equal status, {within} within {:e} \
         ({:.5}%), worst within {worst_ok:.2e}; {} beyond, smallest condition number among them \
         {min_kappa:.2e}; {status_excused} status differences at a boundary",
        got.len(),
        t.rel,
        100.0 * frac,
        beyond.len()
    );
    for (i, e, b) in beyond.iter().take(5) {
        eprintln!(
            "  beyond #{i}: eaf {} vs {}, error {e:.2e}, {b:?}",
            got[*i].eaf, want[*i].eaf
        );
    }
    assert!(
        frac >= t.within,
        "{what}: only {:.5}% within {:e}",
        100.0 * frac,
        t.rel
    );
    for (i, e, b) in &beyond {
        assert!(
            b.kappa >= t.near_singular,
            "{what} #{i}: eaf {} vs reference {}, error {e:.2e}, not near-singular ({b:?})",
            got[*i].eaf,
            want[*i].eaf
        );
    }
    assert!(
        status_excused * 1000 <= got.len().max(1000),
        "{what}: too many status differences ({status_excused})"
    );
}

pub fn reference_pairs(designs: &[Design], poses: &[Pose]) -> Vec<EafValue> {
    designs
        .par_iter()
        .zip(poses)
        .map(|(d, p)| {
            let s = eaf_determinant(&Geometry::from_design(d), p);
            EafValue {
                status: s.status,
                eaf: s.eaf,
            }
        })
        .collect()
}

pub fn random_pairs(n: usize, seed: u64) -> (Vec<Design>, Vec<Pose>) {
    let mut r = rng(seed);
    (0..n).map(|_| random_pair(&mut r)).unzip()
}

/// EAF of random pairs against the reference determinant path.
pub fn check_pairs(e: &dyn Engine, n: usize, t: &Tol) {
    let (designs, poses) = random_pairs(n, 1);
    let t0 = Instant::now();
    let got = e.eaf_pairs(&designs, &poses).unwrap();
    let dt = t0.elapsed().as_secs_f64();
    eprintln!(
        "{} eaf_pairs: {n} pairs in {dt:.3} s ({:.3e} EAF/s, upload included)",
        e.name(),
        n as f64 / dt
    );
    let want = reference_pairs(&designs, &poses);
    compare_samples(
        &format!("{} {:?} pairs", e.name(), e.precision()),
        &designs,
        &poses,
        &got,
        &want,
        t,
    );
}

/// EAF over a designs x poses grid (design-major) against the reference.
pub fn check_grid(e: &dyn Engine, nd: usize, np: usize, t: &Tol) {
    let (designs, _) = random_pairs(nd, 2);
    let (_, poses) = random_pairs(np, 3);
    let t0 = Instant::now();
    let got = e.eaf_grid(&designs, &poses).unwrap();
    let dt = t0.elapsed().as_secs_f64();
    eprintln!(
        "{} eaf_grid: {nd} x {np} in {dt:.3} s ({:.3e} EAF/s)",
        e.name(),
        (nd * np) as f64 / dt
    );
    let (dd, pp): (Vec<Design>, Vec<Pose>) = designs
        .iter()
        .flat_map(|d| poses.iter().map(move |p| (*d, *p)))
        .unzip();
    let want = reference_pairs(&dd, &pp);
    compare_samples(
        &format!("{} {:?} grid", e.name(), e.precision()),
        &dd,
        &pp,
        &got,
        &want,
        t,
    );
}

/// Whether a census difference is excused by a region pose at a boundary.
pub fn design_near_boundary(d: &Design, t: &Tol) -> bool {
    match region_of(d) {
        None => false,
        Some(r) => r.poses.iter().any(|p| near_boundary(&boundary(d, p), t)),
    }
}

/// Whether a link-interference difference is excused: the f64 region link clearance (link to
/// rail or link to link) of the design is within `t.clearance` of the limit (mm).
pub fn design_near_link_limit(d: &Design, limit: f64, t: &Tol) -> bool {
    match region_of(d) {
        None => false,
        Some(r) => {
            let c = region_link_clearance(&Geometry::from_design(d), &r);
            (c.link_rail.distance - limit).abs() <= t.clearance
                || (c.link_link.distance - limit).abs() <= t.clearance
        }
    }
}

/// The violation names of `a` without link interference.
fn names_but_links(a: &Assessment) -> Vec<String> {
    a.violations
        .iter()
        .map(|v| v.name())
        .filter(|n| *n != "link_interference")
        .collect()
}

pub fn compare_assessments(
    what: &str,
    designs: &[Design],
    got: &[Assessment],
    want: &[Assessment],
    link_limit: f64,
    t: &Tol,
) -> usize {
    let mut excused = 0;
    for i in 0..designs.len() {
        let (g, w) = (&got[i], &want[i]);
        let (gc, wc) = (&g.geaf, &w.geaf);
        let names = |a: &Assessment| a.violations.iter().map(|v| v.name()).collect::<Vec<_>>();
        let same_census = gc.poses == wc.poses
            && gc.unreachable == wc.unreachable
            && gc.out_of_stroke == wc.out_of_stroke
            && gc.singular == wc.singular;
        if same_census && names(g) != names(w) && names_but_links(g) == names_but_links(w) {
            assert!(
                design_near_link_limit(&designs[i], link_limit, t),
                "{what} design #{i} {:?}: link interference {:?} vs reference {:?} away from the limit",
                designs[i], names(g), names(w)
            );
            excused += 1;
            continue;
        }
        if !same_census || names(g) != names(w) {
            assert!(
                design_near_boundary(&designs[i], t),
                "{what} design #{i} {:?}: census {gc:?} vs reference {wc:?}, violations {:?} vs {:?}",
                designs[i], names(g), names(w)
            );
            excused += 1;
            continue;
        }
        assert_eq!(g.feasible(), w.feasible(), "{what} design #{i}");
        assert!(
            (gc.stroke_excess - wc.stroke_excess).abs() <= t.excess,
            "{what} design #{i}: stroke excess {} vs {}",
            gc.stroke_excess,
            wc.stroke_excess
        );
        if wc.geaf.is_finite() {
            let e = rel_err(gc.geaf, wc.geaf);
            assert!(
                e <= t.rel,
                "{what} design #{i}: geaf {} vs reference {}, error {e:.2e}",
                gc.geaf,
                wc.geaf
            );
        } else {
            assert!(
                gc.geaf == f64::INFINITY,
                "{what} design #{i}: geaf {} vs inf",
                gc.geaf
            );
        }
        // Static violations are computed by the same host code: identical.
        assert_eq!(g.violations.len(), w.violations.len());
    }
    excused
}

/// GEAF and feasibility of random designs against the reference.
pub fn check_assess(e: &dyn Engine, n: usize, t: &Tol) {
    let mut r = rng(4);
    let mut designs: Vec<Design> = (0..n).map(|_| random_design(&mut r)).collect();
    designs.push(Design::paper_initial());
    designs.push(Design::paper_optimum());
    let base = Problem::new(Design::paper_initial());
    let t0 = Instant::now();
    let got = e.assess(&base, &designs).unwrap();
    let dt = t0.elapsed().as_secs_f64();
    let want: Vec<Assessment> = designs
        .par_iter()
        .map(|d| assess_reference(&base.with_design(*d), EafMethod::Determinant))
        .collect();
    let feasible = want.iter().filter(|a| a.feasible()).count();
    let excused = compare_assessments(
        &format!("{} {:?} assess", e.name(), e.precision()),
        &designs,
        &got,
        &want,
        base.limits.link_clearance,
        t,
    );
    eprintln!(
        "{} assess: {} designs in {dt:.3} s, {feasible} feasible, {excused} census differences at a boundary",
        e.name(),
        designs.len()
    );
    assert!(excused * 100 <= designs.len());
    // The SVD reference engine itself on a few designs.
    let few = &designs[designs.len() - 12..];
    let svd = ReferenceEngine.assess(&base, few).unwrap();
    compare_assessments(
        "vs SVD reference",
        few,
        &got[designs.len() - 12..],
        &svd,
        base.limits.link_clearance,
        t,
    );
}

/// GEAF and feasibility of designs given as level tables ([`Engine::assess_levels`]: a list of
/// random designs' free variables, and a grid over three variables) against the reference,
/// and a sub-range of each table the same as that part of the whole.
pub fn check_assess_levels(e: &dyn Engine, n: usize, t: &Tol) {
    use hsm_engines::engine::LevelTable;
    use hsm_model::design::{Bounds, Var};
    let mut r = rng(5);
    let base = Problem::new(Design::paper_initial());
    let mut values: Vec<[f64; 6]> = (0..n)
        .map(|_| random_design(&mut r).free_vector())
        .collect();
    values.push(Design::paper_optimum().free_vector());
    let b = Bounds::default();
    let axis = |v: Var, k: usize| {
        let [lo, hi] = b.of(v);
        (v, hsm_jobs::sweep::levels(lo, hi, k))
    };
    let tables = [
        ("list", LevelTable::list(base.design, &values)),
        (
            "grid",
            LevelTable::grid(
                base.design,
                vec![axis(Var::L, 7), axis(Var::Beta, 6), axis(Var::Alpha, 5)],
            ),
        ),
    ];
    for (what, table) in &tables {
        let all = 0..table.len();
        let designs = table.designs(all.clone()).unwrap();
        let got = e.assess_levels(&base, table, all).unwrap();
        let want: Vec<Assessment> = designs
            .par_iter()
            .map(|d| assess_reference(&base.with_design(*d), EafMethod::Determinant))
            .collect();
        let excused = compare_assessments(
            &format!("{} {:?} assess_levels {what}", e.name(), e.precision()),
            &designs,
            &got,
            &want,
            base.limits.link_clearance,
            t,
        );
        assert!(excused * 100 <= designs.len(), "{what}: {excused} excused");
        let part = e.assess_levels(&base, table, 7..20).unwrap();
        assert_eq!(part, got[7..20], "{what}: designs 7..20 alone");
    }
}

/// A design-space map computed on the engine, cell by cell against the reference
/// (the assessment of each cell's design): same verdict and GEAF within the tolerance, except
/// for designs with a region pose within the stated epsilon of a boundary.
pub fn check_sweep_map(e: &dyn Engine, t: &Tol) {
    use hsm_model::design::Var;
    let base = Problem::new(Design::paper_optimum());
    for (x, y) in [(Var::L, Var::RB), (Var::Beta, Var::Alpha)] {
        let n = 16;
        let map = hsm_jobs::sweep::compute_map(e, &base, x, y, n, 100, &|_| {}).unwrap();
        let designs: Vec<Design> = (0..n)
            .flat_map(|i| (0..n).map(move |j| (i, j)))
            .map(|(i, j)| map.design(&base.design, i, j))
            .collect();
        let cells: Vec<_> = (0..n)
            .flat_map(|i| (0..n).map(move |j| (i, j)))
            .map(|(i, j)| *map.cell(i, j))
            .collect();
        let mut excused = 0;
        for (k, (d, c)) in designs.iter().zip(&cells).enumerate() {
            let w = assess_reference(&base.with_design(*d), EafMethod::Determinant);
            if c.feasible() != w.feasible() {
                assert!(
                    design_near_boundary(d, t)
                        || design_near_link_limit(d, base.limits.link_clearance, t),
                    "{}-{} cell {k} {d:?}: feasible {} vs reference {}",
                    x.name(),
                    y.name(),
                    c.feasible(),
                    w.feasible()
                );
                excused += 1;
                continue;
            }
            if w.geaf.geaf.is_finite() && c.geaf.is_finite() {
                let err = rel_err(c.geaf, w.geaf.geaf);
                assert!(
                    err <= t.rel,
                    "{}-{} cell {k}: GEAF {} vs reference {}, error {err:.2e}",
                    x.name(),
                    y.name(),
                    c.geaf,
                    w.geaf.geaf
                );
            }
        }
        assert!(
            excused * 50 <= designs.len(),
            "{excused} cells differ in verdict"
        );
    }
}

/// Monte Carlo 3 sigma against the CPU Monte Carlo and the analytic value.
pub fn check_montecarlo(e: &dyn Engine, trials: u64) {
    let p = Problem::new(Design::paper_initial());
    let t0 = Instant::now();
    let g = e.montecarlo(&p, trials, 11, &|_| {}).unwrap();
    let dt = t0.elapsed().as_secs_f64();
    let poses = p.region.pose_count() as f64;
    eprintln!(
        "{} montecarlo: {trials} trials x {poses} poses in {dt:.3} s ({:.3e} trial-poses/s)",
        e.name(),
        trials as f64 * poses / dt
    );
    let c = montecarlo::run(&p, trials, 11, &|_| {}).unwrap();
    assert_eq!(g.trials, trials);
    for j in 0..6 {
        let (gm, cm, a) = (
            g.three_sigma_mc[j],
            c.three_sigma_mc[j],
            g.three_sigma_analytic[j],
        );
        eprintln!("  component {j}: gpu {gm:.6e} cpu {cm:.6e} analytic {a:.6e}");
        assert!(
            rel_err(gm, cm) <= 0.01,
            "component {j}: {} {gm} vs cpu {cm}",
            e.name()
        );
        assert!(
            rel_err(gm, a) <= 0.02,
            "component {j}: {} {gm} vs analytic {a}",
            e.name()
        );
        assert!(
            rel_err(cm, a) <= 0.02,
            "component {j}: cpu {cm} vs analytic {a}"
        );
        assert!(rel_err(g.three_sigma_analytic[j], c.three_sigma_analytic[j]) <= 1e-12);
        assert!(
            rel_err(g.max_abs[j], c.max_abs[j]) <= 1e-3,
            "max_abs {j}: {} vs {}",
            g.max_abs[j],
            c.max_abs[j]
        );
    }
}

/// Points where the reference status changes along the segment `from`-`to` (`samples`
/// evenly spaced points, each change bisected to ~1e-9 mm).
fn status_changes(g: &Geometry, angles: &Vec3, from: Vec3, to: Vec3, samples: usize) -> Vec<Vec3> {
    let status = |p: &Vec3| {
        hsm_model::accuracy::eaf_svd(
            g,
            &Pose {
                position: *p,
                angles: *angles,
            },
        )
        .status
    };
    let at = |s: f64| from + (to - from) * s;
    let mut out = Vec::new();
    let mut prev = (0.0, status(&from));
    for k in 1..samples {
        let s = k as f64 / (samples - 1) as f64;
        let st = status(&at(s));
        if st != prev.1 {
            let (mut lo, mut hi) = (prev.0, s);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if status(&at(mid)) == prev.1 {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            out.push(at(0.5 * (lo + hi)));
        }
        prev = (s, st);
    }
    out
}

/// The constant-orientation workspace's statuses ([`Engine::position_statuses`]) of both paper
/// designs at three orientations against the reference engine's: a 12^3 grid over each
/// workspace box, and grids of 21 points 1e-6 mm apart across every status change (stroke
/// limits, the unreachable boundary, ...) on the axis and on the x line at the region
/// centre's height. A status may differ only at a boundary within the engine's tolerance.
pub fn check_workspace(e: &dyn Engine, t: &Tol) {
    use hsm_engines::engine::PositionGrid;
    use hsm_jobs::workspace::{bounds::workspace_box, grid::cell_size};
    use hsm_model::math::rotation_xyz;
    let t0 = Instant::now();
    let mut points = 0usize;
    for d in [Design::paper_initial(), Design::paper_optimum()] {
        let g = Geometry::from_design(&d);
        for deg in [[0.0, 0.0, 0.0], [5.0, -5.0, 10.0], [-15.0, 10.0, 30.0]] {
            let angles = Vec3::from_fn(|k, _| f64::to_radians(deg[k]));
            let b = workspace_box(&g, &rotation_xyz(angles.x, angles.y, angles.z));
            let n = 12;
            let mut grids = vec![PositionGrid {
                lo: b.lo,
                step: cell_size(&b, n),
                first: [0; 3],
                n: [n; 3],
            }];
            // the x line at the region centre's height
            let (zl, zh) = g.z_limits().unwrap();
            let zm = zl + (zh - zl) / 3.0;
            let lines = [
                (
                    Vec3::new(0.0, 0.0, b.lo[2]),
                    Vec3::new(0.0, 0.0, b.hi[2]),
                    2,
                ),
                (Vec3::new(b.lo[0], 0.0, zm), Vec3::new(b.hi[0], 0.0, zm), 0),
            ];
            let mut crossings = 0;
            for (from, to, axis) in lines {
                let changes = status_changes(&g, &angles, from, to, 400);
                crossings += changes.len();
                for p in changes {
                    let step = 1e-6;
                    let mut lo = [p.x, p.y, p.z];
                    let mut st = [1.0; 3];
                    let mut cnt = [1; 3];
                    for k in 0..3 {
                        lo[k] -= 0.5 * st[k];
                    }
                    lo[axis] = p[axis] - 10.5 * step;
                    st[axis] = step;
                    cnt[axis] = 21;
                    grids.push(PositionGrid {
                        lo,
                        step: st,
                        first: [0; 3],
                        n: cnt,
                    });
                }
            }
            assert!(
                crossings >= 2,
                "{deg:?}: {crossings} status changes on the lines"
            );
            for (k, grid) in grids.iter().enumerate() {
                let got = e.position_statuses(&d, &angles, grid).unwrap();
                // The definition, point by point (f64 SVD status, then the workspace's order of
                // verdicts), not an engine's path: the reference engine is checked too.
                let want: Vec<PoseStatus> = (0..grid.len())
                    .map(|i| {
                        let pose = Pose {
                            position: grid.point(i),
                            angles,
                        };
                        hsm_model::accuracy::eaf_svd(&g, &pose)
                            .status
                            .at_position_of(&g, &(&pose).into())
                    })
                    .collect();
                assert_eq!(got.len(), grid.len());
                points += grid.len();
                if k > 0 {
                    // the fine grid straddles the change
                    assert!(want.iter().any(|s| *s != want[0]), "{deg:?} grid {k}");
                }
                let mut differ = 0;
                for (i, (a, w)) in got.iter().zip(&want).enumerate() {
                    if a != w {
                        let pose = Pose {
                            position: grid.point(i),
                            angles,
                        };
                        let bd = boundary(&d, &pose);
                        assert!(
                            near_boundary(&bd, t),
                            "{} {deg:?} grid {k} point {i} {:?}: {a:?} vs reference {w:?} away \
                             from any boundary ({bd:?})",
                            e.name(),
                            pose.position
                        );
                        differ += 1;
                    }
                }
                if k == 0 {
                    assert!(differ * 100 <= grid.len(), "{deg:?}: {differ} differ");
                    for s in [
                        PoseStatus::Ok,
                        PoseStatus::OutOfStroke,
                        PoseStatus::Unreachable,
                    ] {
                        assert!(want.contains(&s), "{deg:?}: no {s:?} point");
                    }
                }
            }
        }
    }
    check_singular_positions(e);
    eprintln!(
        "{} position_statuses: {points} points in {:.3} s (reference included)",
        e.name(),
        t0.elapsed().as_secs_f64()
    );
}

/// The workspace's order of verdicts ([`PoseStatus::at_position`]) at genuinely singular
/// points (det G through zero, [`type2_singular_pose`] of random designs): with a stroke that
/// holds every slider the point is singular, with one that does not it is out of stroke,
/// while its pose status is singular in both.
fn check_singular_positions(e: &dyn Engine) {
    use hsm_engines::engine::PositionGrid;
    let mut r = rng(31);
    let mut checked = 0;
    for _ in 0..1000 {
        if checked == 4 {
            break;
        }
        let d = random_design(&mut r);
        let Some(p) = type2_singular_pose(&d) else {
            continue;
        };
        let sol = inverse(&Geometry::from_design(&d), &p).unwrap();
        let lo = sol.lambda.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = sol.lambda.iter().copied().fold(0.0, f64::max);
        if lo < 1.0 {
            continue;
        }
        // One point exactly at p (step 0).
        let grid = PositionGrid {
            lo: [p.position.x, p.position.y, p.position.z],
            step: [0.0; 3],
            first: [0; 3],
            n: [1, 1, 1],
        };
        for (lambda_max, want) in [
            (hi + 1.0, PoseStatus::Singular),
            (0.5 * hi, PoseStatus::OutOfStroke),
        ] {
            let d = Design { lambda_max, ..d };
            assert_eq!(
                e.eaf_grid(&[d], &[p]).unwrap()[0].status,
                PoseStatus::Singular,
                "{} {d:?} {p:?}",
                e.name()
            );
            let got = e.position_statuses(&d, &p.angles, &grid).unwrap();
            assert_eq!(got, [want], "{} {d:?} {p:?}", e.name());
        }
        checked += 1;
    }
    assert_eq!(
        checked, 4,
        "too few singular poses with every slider above 1 mm"
    );
}

/// Tolerances of the exact-kinematics Monte Carlo against the fast f64 CPU on the same draws.
#[derive(Debug, Clone, Copy)]
pub struct ExactTol {
    /// Relative error of three_sigma_exact and of three_sigma_mc.
    pub three_sigma: f64,
    /// Relative error of linearisation_error (the largest |dX_exact - E d_eps|) and of the
    /// linearisation ratio.
    pub linearisation: f64,
}

/// The f64 engines: the same root to ~1e-13 mm (the chord's remaining error).
pub const EXACT_F64_TOL: ExactTol = ExactTol {
    three_sigma: 1e-10,
    linearisation: 1e-6,
};

/// The f32 GPU: draws rounded to f32 (relative ~1e-7 per error, ~1e-6 through the ball's pow,
/// sin and cos), nominal quantities and G^-1 rounded to f32, the difference y = dX_exact -
/// E d_eps solved in f32 directly. Measured on lavapipe (both paper designs, x1 and x100, 500
/// trials): 3 sigma within 1.2e-7, linearisation error and ratio within 3.6e-7 of the f64 CPU.
pub const EXACT_F32_TOL: ExactTol = ExactTol {
    three_sigma: 1e-6,
    linearisation: 1e-5,
};

/// The exact-kinematics Monte Carlo against the fast f64 CPU engine (same seed, same draws), at
/// Table 2's budget and at 100 times it.
pub fn check_montecarlo_exact(e: &dyn Engine, trials: u64, t: &ExactTol) {
    let cpu = hsm_engines::fast::FastEngine::new();
    for d in [Design::paper_initial(), Design::paper_optimum()] {
        let p = Problem::new(d);
        for scale in [1.0, 100.0] {
            let t0 = Instant::now();
            let g = e.montecarlo_exact(&p, trials, 11, scale, &|_| {}).unwrap();
            let dt = t0.elapsed().as_secs_f64();
            let c = cpu
                .montecarlo_exact(&p, trials, 11, scale, &|_| {})
                .unwrap();
            let poses = p.region.pose_count() as f64;
            eprintln!(
                "{} montecarlo_exact x{scale}: {trials} trials x {poses} poses in {dt:.3} s ({:.3e} trial-poses/s), {:.2} iterations, {} failed",
                e.name(),
                trials as f64 * poses / dt,
                g.convergence.iterations_mean,
                g.convergence.failed
            );
            assert_eq!(g.convergence.failed, 0, "{}: failed runs", e.name());
            assert_eq!(g.linear.trials, trials);
            let mut worst = [0.0f64; 4];
            for j in 0..6 {
                let errs = [
                    rel_err(g.three_sigma_exact[j], c.three_sigma_exact[j]),
                    rel_err(g.linear.three_sigma_mc[j], c.linear.three_sigma_mc[j]),
                    rel_err(g.linearisation_error[j], c.linearisation_error[j]),
                    rel_err(g.linearisation_ratio[j], c.linearisation_ratio[j]),
                ];
                for (w, x) in worst.iter_mut().zip(errs) {
                    *w = w.max(x);
                }
                assert!(
                    errs[0] <= t.three_sigma && errs[1] <= t.three_sigma,
                    "component {j} x{scale}: 3 sigma exact {} vs cpu {}, linear {} vs {}",
                    g.three_sigma_exact[j],
                    c.three_sigma_exact[j],
                    g.linear.three_sigma_mc[j],
                    c.linear.three_sigma_mc[j]
                );
                assert!(
                    errs[2] <= t.linearisation && errs[3] <= t.linearisation,
                    "component {j} x{scale}: linearisation error {} vs cpu {}, ratio {} vs {}",
                    g.linearisation_error[j],
                    c.linearisation_error[j],
                    g.linearisation_ratio[j],
                    c.linearisation_ratio[j]
                );
                assert!(rel_err(g.three_sigma_exact[j], c.three_sigma_exact[j]).is_finite());
            }
            eprintln!(
                "  relative error vs f64 cpu: 3 sigma exact {:.2e}, 3 sigma linear {:.2e}, linearisation error {:.2e}, ratio {:.2e}",
                worst[0], worst[1], worst[2], worst[3]
            );
        }
    }
}

/// `[task]` on the engine against the reference: the task reports of designs near the paper
/// optimum and random ones (poses, failing poses by reason, the worst pose, its reason and
/// margin), and the assessments with the task (`assess`, `assess_levels`, a sweep summary's
/// count of designs violating it). A difference is excused only where some task pose of the
/// design sits at a status boundary (the f32 device's statuses there may differ) or its
/// smallest link clearance within `t.clearance` of the limit; the f64 engines have no excuse.
pub fn check_task(e: &dyn Engine, t: &Tol) {
    use hsm_model::design::{TaskShape, TaskSpace};
    let near_optimum = TaskSpace {
        shape: TaskShape::Cylinder {
            radius: 120.0,
            height: 120.0,
        },
        offset_z: 40.0,
        tilt: 4.0,
        levels: 2,
        grid: 4,
        max_error: Some([30.0, 30.0, 20.0, 0.003, 0.003, 0.003]),
    };
    // Larger than most designs serve: stroke, reach and links fail too.
    let large = TaskSpace {
        shape: TaskShape::Box {
            half_x: 300.0,
            half_y: 250.0,
            half_z: 250.0,
        },
        offset_z: 0.0,
        tilt: 8.0,
        levels: 2,
        grid: 3,
        max_error: None,
    };
    let mut reasons = std::collections::BTreeSet::new();
    check_task_with(e, t, near_optimum, 2, &mut reasons);
    check_task_with(e, t, large, 0, &mut reasons);
    use hsm_model::constraints::TaskReason;
    for r in [
        TaskReason::OutOfStroke,
        TaskReason::LinkInterference,
        TaskReason::Accuracy,
    ] {
        assert!(reasons.contains(&r), "no worst pose {r}: {reasons:?}");
    }
}

fn check_task_with(
    e: &dyn Engine,
    t: &Tol,
    task: hsm_model::design::TaskSpace,
    min_passing: usize,
    reasons: &mut std::collections::BTreeSet<hsm_model::constraints::TaskReason>,
) {
    use hsm_engines::engine::{task_reports, LevelTable};
    use hsm_model::constraints::ConstraintKind;
    use hsm_model::design::{Bounds, Var};
    use hsm_model::task::task_poses;
    let base = Problem {
        task: Some(task),
        ..Problem::new(Design::paper_optimum())
    };
    // Near the optimum (most satisfy the other constraints, so the task is evaluated), and
    // anywhere in the bounds.
    let mut r = rng(41);
    let b = Bounds::default();
    let mut designs = vec![Design::paper_optimum(), Design::paper_initial()];
    let x0 = Design::paper_optimum().free_vector();
    for k in 0..58 {
        if k % 4 == 3 {
            designs.push(random_design(&mut r));
            continue;
        }
        let x: Vec<f64> = Var::ALL
            .iter()
            .zip(x0)
            .map(|(v, x)| {
                let [lo, hi] = b.of(*v);
                (x + 0.08 * (hi - lo) * (2.0 * rand::Rng::random::<f64>(&mut r) - 1.0))
                    .clamp(lo, hi)
            })
            .collect();
        designs.push(Design::paper_optimum().with_free_vector(&x));
    }
    let got = task_reports(e, &base, &designs).unwrap();
    let want = task_reports(&ReferenceEngine, &base, &designs).unwrap();
    let limit = base.limits.link_clearance;
    let near = |i: usize| {
        let d = &designs[i];
        let g = Geometry::from_design(d);
        let poses = task_poses(&base.with_design(*d), &g).unwrap_or_default();
        poses.iter().any(|p| near_boundary(&boundary(d, p), t))
            || want[i].is_some_and(|w| (w.clearance - limit).abs() <= t.clearance)
    };
    let (mut excused, mut failing, mut passing) = (0, 0, 0);
    for i in 0..designs.len() {
        let (g, w) = (&got[i], &want[i]);
        let key = |r: &Option<hsm_model::task::TaskReport>| {
            r.map(|r| {
                (
                    r.poses,
                    r.failing,
                    r.by_reason,
                    r.worst.map(|w| (w.index, w.reason, w.unit, w.component)),
                )
            })
        };
        if key(g) != key(w) {
            assert!(
                near(i),
                "{} design #{i} {:?}: task {g:?} vs reference {w:?}",
                e.name(),
                designs[i]
            );
            excused += 1;
            continue;
        }
        if let (Some(g), Some(w)) = (g, w) {
            if let (Some(a), Some(b)) = (g.worst, w.worst) {
                // Measured in f64 on the host at the same pose: the same margin.
                assert!(
                    (a.margin - b.margin).abs() <= 1e-9 * (1.0 + b.margin.abs()),
                    "{} design #{i}: margin {} vs {}",
                    e.name(),
                    a.margin,
                    b.margin
                );
                failing += 1;
                reasons.insert(b.reason);
            } else {
                passing += 1;
            }
        }
    }
    eprintln!(
        "{} task: {} designs, {failing} failing and {passing} passing as the reference, {excused} excused",
        e.name(),
        designs.len()
    );
    assert!(
        failing >= 5 && passing >= min_passing,
        "{failing} failing, {passing} passing"
    );
    assert!(excused * 20 <= designs.len(), "{excused} excused");
    // The assessments: the same violations (the task's only where the rest holds).
    let got = e.assess(&base, &designs).unwrap();
    let want = ReferenceEngine.assess(&base, &designs).unwrap();
    let names = |a: &Assessment| a.violations.iter().map(|v| v.name()).collect::<Vec<_>>();
    let mut with_task = 0;
    for i in 0..designs.len() {
        if names(&got[i]) != names(&want[i]) {
            assert!(
                near(i)
                    || design_near_boundary(&designs[i], t)
                    || design_near_link_limit(&designs[i], limit, t),
                "{} design #{i}: {:?} vs reference {:?}",
                e.name(),
                names(&got[i]),
                names(&want[i])
            );
        }
        with_task += usize::from(names(&got[i]).iter().any(|n| n == "task"));
    }
    assert!(with_task >= 1, "{with_task} designs violate the task");
    // Level tables and a sweep summary on the engine: the designs the table builds (their
    // angles through degrees and back), against the reference's verdicts on them.
    let values: Vec<[f64; 6]> = designs.iter().map(|d| d.free_vector()).collect();
    let table = LevelTable::list(base.design, &values);
    let built = table.designs(0..table.len()).unwrap();
    let levels = e.assess_levels(&base, &table, 0..table.len()).unwrap();
    let want = ReferenceEngine.assess(&base, &built).unwrap();
    let mut violating = 0;
    let mut feasible = 0;
    for i in 0..built.len() {
        if names(&levels[i]) != names(&want[i]) {
            assert!(
                near(i)
                    || design_near_boundary(&built[i], t)
                    || design_near_link_limit(&built[i], limit, t),
                "{} assess_levels design #{i}: {:?} vs reference {:?}",
                e.name(),
                names(&levels[i]),
                names(&want[i])
            );
        }
        violating += usize::from(names(&levels[i]).iter().any(|n| n == "task"));
        feasible += usize::from(levels[i].feasible() && levels[i].geaf.geaf.is_finite());
    }
    let s = e
        .summarise_levels(&base, &table, 0..table.len(), 4)
        .unwrap();
    assert_eq!(
        s.violations[ConstraintKind::Task.code()],
        violating as u64,
        "{} summarise_levels",
        e.name()
    );
    assert_eq!(s.feasible, feasible as u64, "{} summarise_levels", e.name());
}

/// `Engine::volumes` against the f64 column kernel (`hsm_model::room::column_volume`) on the
/// paper's designs and 40 random ones, with links clear (50 mm) and interfering (100 mm), and
/// with an accuracy limit (V_T): f64 engines to 1e-9 of the volume, f32 to 2e-3 (its roots and
/// distances move the link rule's verdict at a few cells; the volumes are continuous).
pub fn check_volumes(e: &dyn Engine) {
    use hsm_model::position_error::PositionAccuracy;
    use hsm_model::room::{column_volume, VolumeSpec};
    let tol = match e.precision() {
        hsm_engines::engine::Precision::F32 => 2e-3,
        hsm_engines::engine::Precision::F64 => 1e-9,
    };
    let mut r = rng(57);
    let mut designs = vec![Design::paper_initial(), Design::paper_optimum()];
    designs.extend((0..40).map(|_| random_design(&mut r)));
    let pa = PositionAccuracy::new(&Default::default());
    for (clearance, max_error_um) in [(50.0, None), (100.0, None), (50.0, Some([30.0; 3]))] {
        let spec = VolumeSpec {
            columns: 24,
            link_clearance: clearance,
            max_error_um,
        };
        let got = e.volumes(&designs, &spec, &pa).unwrap();
        assert_eq!(got.len(), designs.len());
        for (d, g) in designs.iter().zip(&got) {
            let want = column_volume(d, &spec, Some(&pa));
            let scale = want.volume_mm3.max(1e3);
            let close = |a: f64, b: f64| (a - b).abs() <= tol * scale;
            assert!(
                close(g.volume_mm3, want.volume_mm3),
                "{d:?}: {g:?} / {want:?}"
            );
            assert!(
                close(g.volume_collision_free_mm3, want.volume_collision_free_mm3),
                "{d:?} {clearance}: {g:?} / {want:?}"
            );
            match (g.volume_accurate_mm3, want.volume_accurate_mm3) {
                (Some(a), Some(b)) => assert!(close(a, b), "{d:?}: {g:?} / {want:?}"),
                (None, None) => {}
                other => panic!("{d:?}: the accurate volume {other:?}"),
            }
        }
    }
}
