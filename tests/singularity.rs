//! The unit-free singularity verdict (docs/model.md, Singular configurations): invariant under a
//! change of length unit, never singular at a condition number <= 1e6 of the length-scaled G,
//! singular at genuinely singular poses; the reference and the fast engine agree.

mod common;

use common::{random_design, random_pair, rng, type2_singular_pose};
use hsm_engines::engine::{EafValue, Engine};
use hsm_engines::fast::FastEngine;
use hsm_model::accuracy::{eaf_determinant, eaf_svd, PoseStatus};
use hsm_model::design::Design;
use hsm_model::error_model::{
    condition_number, is_singular, legacy_hadamard_singular, plucker_matrix, scaled_plucker_matrix,
    KAPPA_SINGULAR,
};
use hsm_model::geometry::Geometry;
use hsm_model::kinematics::{inverse, IkSolution, Pose};

/// `n` random pairs whose pose is reachable.
fn reachable_pairs(seed: u64, n: usize) -> Vec<(Design, Pose)> {
    let mut r = rng(seed);
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        let (d, p) = random_pair(&mut r);
        if inverse(&Geometry::from_design(&d), &p).is_ok() {
            out.push((d, p));
        }
    }
    out
}

/// Every length of a design and a pose multiplied by `s`.
fn scaled(d: &Design, p: &Pose, s: f64) -> (Design, Pose) {
    let d = Design {
        r_a: d.r_a * s,
        lambda_max: d.lambda_max * s,
        h: d.h * s,
        l: d.l * s,
        r_b: d.r_b * s,
        ..*d
    };
    let p = Pose {
        position: p.position * s,
        ..*p
    };
    (d, p)
}

/// kappa of G with its moment columns divided by R_B (the design's, as the issue measures it).
fn kappa(d: &Design, p: &Pose, sol: &IkSolution) -> f64 {
    condition_number(&scaled_plucker_matrix(
        &plucker_matrix(sol, &p.position),
        d.r_b,
    ))
}

fn fast_values(pairs: &[(Design, Pose)]) -> Vec<EafValue> {
    let (d, p): (Vec<Design>, Vec<Pose>) = pairs.iter().copied().unzip();
    FastEngine::with_threads(1)
        .unwrap()
        .eaf_pairs(&d, &p)
        .unwrap()
}

/// How close a pose is to a reachability or stroke boundary (relative), where a change of unit
/// may flip the status by rounding alone.
fn near_status_boundary(d: &Design, p: &Pose) -> bool {
    let g = Geometry::from_design(d);
    let r = p.rotation();
    (0..6).any(|i| {
        let b = p.position + r * g.bp[i];
        let dd = b - g.a0[i];
        let ad = g.a[i].dot(&dd);
        let disc = ad * ad - dd.norm_squared() + g.l[i] * g.l[i];
        let lambda = ad - disc.max(0.0).sqrt();
        disc.abs() < 1e-9 * g.l[i] * g.l[i]
            || lambda.abs() < 1e-9 * g.lambda_max
            || (lambda - g.lambda_max).abs() < 1e-9 * g.lambda_max
    })
}

#[test]
fn verdict_is_unit_free_and_eaf_scales_as_length_to_the_minus_three() {
    // E's position rows are unit-free and its angle rows 1/length, so EAF = prod sigma(E)
    // scales by s^-3 when every length does.
    let pairs = reachable_pairs(21, 2000);
    let base_fast = fast_values(&pairs);
    let mut singular_seen = 0;
    for s in [1000.0, 0.001] {
        let sc: Vec<_> = pairs.iter().map(|(d, p)| scaled(d, p, s)).collect();
        let fast = fast_values(&sc);
        for (k, ((d, p), (ds, ps))) in pairs.iter().zip(&sc).enumerate() {
            if near_status_boundary(d, p) {
                continue;
            }
            let (g, gs) = (Geometry::from_design(d), Geometry::from_design(ds));
            let a = eaf_svd(&g, p);
            let b = eaf_svd(&gs, ps);
            assert_eq!(a.status, b.status, "pair {k}, scale {s}: reference verdict");
            assert_eq!(
                eaf_determinant(&gs, ps).status,
                b.status,
                "pair {k}, scale {s}: determinant path"
            );
            assert_eq!(base_fast[k].status, a.status, "pair {k}: fast vs reference");
            assert_eq!(
                fast[k].status, a.status,
                "pair {k}, scale {s}: fast verdict"
            );
            if a.status == PoseStatus::Singular {
                singular_seen += 1;
                continue;
            }
            let want = a.eaf * s.powi(-3);
            for (what, got) in [("reference", b.eaf), ("fast", fast[k].eaf)] {
                assert!(
                    ((got - want) / want).abs() < 1e-9,
                    "pair {k}, scale {s}: {what} EAF {got:e}, expected {want:e} = {:e} s^-3",
                    a.eaf
                );
            }
        }
    }
    // Random reachable poses are well conditioned: none is singular.
    assert_eq!(singular_seen, 0);
}

#[test]
fn no_pose_with_kappa_up_to_1e6_is_singular() {
    let pairs = reachable_pairs(22, 10_000);
    let fast = fast_values(&pairs);
    let mut max_kappa: f64 = 0.0;
    let mut legacy_singular = 0;
    for (k, (d, p)) in pairs.iter().enumerate() {
        let g = Geometry::from_design(d);
        let sol = inverse(&g, p).unwrap();
        let kap = kappa(d, p, &sol);
        max_kappa = max_kappa.max(kap);
        let reference = eaf_svd(&g, p);
        if kap <= 1e6 {
            assert_ne!(
                reference.status,
                PoseStatus::Singular,
                "pair {k}: kappa {kap:e}"
            );
            assert_ne!(
                fast[k].status,
                PoseStatus::Singular,
                "pair {k}: kappa {kap:e}"
            );
            assert!(
                reference.eaf.is_finite() && fast[k].eaf.is_finite(),
                "pair {k}"
            );
            let rel = ((fast[k].eaf - reference.eaf) / reference.eaf).abs();
            assert!(
                rel < 1e-10,
                "pair {k}: fast EAF {} vs {}",
                fast[k].eaf,
                reference.eaf
            );
        }
        let gm = plucker_matrix(&sol, &p.position);
        if legacy_hadamard_singular(&sol, &gm, gm.determinant()) {
            legacy_singular += 1;
        }
    }
    eprintln!(
        "max kappa {max_kappa:e}; the old Hadamard test called {legacy_singular} of 10^4 singular"
    );
    assert!(max_kappa < 1e6, "max kappa {max_kappa:e}");
    // The old test did call some of these well-conditioned poses singular (issue 9).
    assert!(legacy_singular > 0);
}

#[test]
fn genuinely_singular_poses_are_singular() {
    // Type II: det G through zero along a rotation about z.
    let mut r = rng(23);
    let mut found = Vec::new();
    while found.len() < 5 {
        let d = random_design(&mut r);
        if let Some(p) = type2_singular_pose(&d) {
            found.push((d, p));
        }
    }
    let fast = fast_values(&found);
    for (k, (d, p)) in found.iter().enumerate() {
        let g = Geometry::from_design(d);
        let sol = inverse(&g, p).unwrap();
        let kap = kappa(d, p, &sol);
        assert!(kap > KAPPA_SINGULAR, "pose {k}: kappa {kap:e}");
        assert_eq!(eaf_svd(&g, p).status, PoseStatus::Singular, "pose {k}");
        assert_eq!(eaf_determinant(&g, p).status, PoseStatus::Singular);
        assert_eq!(
            fast[k].status,
            PoseStatus::Singular,
            "pose {k}: {:?}",
            fast[k]
        );
        assert_eq!(fast[k].eaf, f64::INFINITY);
        // Singular in metres too.
        let (dm, pm) = scaled(d, p, 0.001);
        assert_eq!(
            eaf_svd(&Geometry::from_design(&dm), &pm).status,
            PoseStatus::Singular
        );
    }
    // Type I: a link perpendicular to its rail (c_0 = 0).
    let (d, p) = reachable_pairs(24, 1)[0];
    let g = Geometry::from_design(&d);
    let mut sol = inverse(&g, &p).unwrap();
    let gm = plucker_matrix(&sol, &p.position);
    assert!(!is_singular(&sol, &gm));
    sol.c[0] = 0.0;
    assert!(is_singular(&sol, &gm));
    // A rank-deficient G built directly: two equal rows.
    let mut sol = inverse(&g, &p).unwrap();
    sol.n[1] = sol.n[0];
    sol.b[1] = sol.b[0];
    let gm = plucker_matrix(&sol, &p.position);
    assert!(is_singular(&sol, &gm));
}

#[test]
fn fast_and_reference_agree_across_the_threshold() {
    // Walk away from a Type II singular pose along phi: kappa ~ 1/offset spans the band where
    // the fast engine's bounds cannot decide and it takes the SVD, on both sides of the
    // threshold.
    let mut r = rng(26);
    let mut pairs = Vec::new();
    let mut kappas = Vec::new();
    while pairs.len() < 200 {
        let d = random_design(&mut r);
        let Some(p0) = type2_singular_pose(&d) else {
            continue;
        };
        for e in 2..=12 {
            for sign in [-1.0, 1.0] {
                let mut p = p0;
                p.angles.z += sign * 10f64.powi(-e) * (1.0 + 0.37 * e as f64);
                let g = Geometry::from_design(&d);
                let Ok(sol) = inverse(&g, &p) else { continue };
                kappas.push(kappa(&d, &p, &sol));
                pairs.push((d, p));
            }
        }
    }
    let fast = fast_values(&pairs);
    let (mut below, mut above) = (0, 0);
    for (k, ((d, p), kap)) in pairs.iter().zip(&kappas).enumerate() {
        let reference = eaf_svd(&Geometry::from_design(d), p);
        // Within rounding of the threshold the two may legitimately differ.
        if (kap / KAPPA_SINGULAR - 1.0).abs() < 1e-6 {
            continue;
        }
        assert_eq!(
            fast[k].status, reference.status,
            "pair {k}: kappa {kap:e}, fast {:?} vs reference {reference:?}",
            fast[k]
        );
        if *kap <= 1e6 {
            assert_ne!(
                reference.status,
                PoseStatus::Singular,
                "pair {k}: kappa {kap:e}"
            );
            below += usize::from(*kap > 1e4);
        } else {
            assert_eq!(
                reference.status,
                PoseStatus::Singular,
                "pair {k}: kappa {kap:e}"
            );
            above += 1;
        }
    }
    eprintln!("{below} poses with kappa in 1e4..1e6, {above} above 1e6");
    assert!(
        below > 10 && above > 10,
        "{below} poses in 1e4..1e6, {above} above"
    );
}

/// A random orthogonal 6 x 6 matrix (the Q of a uniform random matrix).
fn random_orthogonal(r: &mut rand_xoshiro::Xoshiro256PlusPlus) -> hsm_model::math::Mat6 {
    hsm_model::math::Mat6::from_fn(|_, _| rand::Rng::random_range(r, -1.0..1.0))
        .qr()
        .q()
}

/// The second tier of the fast verdict (kappa_F = ||G||_F ||G^-1||_F) never disagrees with
/// the SVD where it decides: matrices U diag(sigma) V^T with random orthogonal U, V and
/// condition numbers log-uniform over 1e3 .. 1e9 (around the 1e6 threshold), singular values
/// spread geometrically or clustered at the ends. It decides most of them: only kappa within
/// its factor-6 band around the threshold (kappa_F / 6 <= kappa <= kappa_F: kappa in about
/// 1.65e5 .. 6.1e6, narrower for these spectra) needs the SVD.
#[test]
fn inverse_bound_tier_agrees_with_the_svd() {
    use hsm_engines::fast::inverse_bound_verdict;
    use hsm_model::error_model::BoundVerdict;
    use hsm_model::math::Mat6;
    let mut r = rng(41);
    let (mut regular, mut singular, mut open) = (0, 0, 0);
    for k in 0..4000 {
        let kappa = 10f64.powf(rand::Rng::random_range(&mut r, 3.0..9.0));
        let sigma: [f64; 6] = match k % 3 {
            0 => std::array::from_fn(|i| kappa.powf(-(i as f64) / 5.0)),
            1 => std::array::from_fn(|i| if i < 5 { 1.0 } else { 1.0 / kappa }),
            _ => std::array::from_fn(|i| if i == 0 { 1.0 } else { 1.0 / kappa }),
        };
        let m = random_orthogonal(&mut r)
            * Mat6::from_diagonal(&hsm_model::math::Vec6::from_column_slice(&sigma))
            * random_orthogonal(&mut r).transpose();
        let svd = condition_number(&m);
        match inverse_bound_verdict(&m) {
            BoundVerdict::Regular => {
                regular += 1;
                assert!(svd <= KAPPA_SINGULAR, "kappa {svd:e} called regular");
            }
            BoundVerdict::Singular => {
                singular += 1;
                assert!(svd > KAPPA_SINGULAR, "kappa {svd:e} called singular");
            }
            BoundVerdict::Undecided => {
                open += 1;
                assert!(
                    svd > KAPPA_SINGULAR / 6.1 && svd < 6.2 * KAPPA_SINGULAR,
                    "kappa {svd:e} left open"
                );
            }
        }
    }
    eprintln!("{regular} regular, {singular} singular, {open} open of 4000");
    assert!(regular > 1000 && singular > 1000 && open > 0 && open < 800);
}

/// The first tier's bounds on kappa from the Frobenius norm and the determinant
/// (`F / (sqrt 6 |det|^(1/6)) <= kappa <= F^6 / (108 |det|)`, [`bound_flags`]) hold on
/// matrices U diag(sigma) V^T with random orthogonal U, V and random spectra over twelve
/// decades, and the upper one is attained (to rounding) at the spectrum of its derivation,
/// sigma^2 proportional to (1/3, 1/6, 1/6, 1/6, 1/6) with sigma_6 -> 0, so no larger
/// divisor than 108 is valid; the former 5^(5/2) = 55.9 was looser by 1.93. The regular flag
/// is set exactly where the upper bound is at most 1e6 / 1.01.
#[test]
fn first_tier_bounds_hold_and_the_upper_one_is_tight() {
    use hsm_model::error_model::{bound_flags, BOUND_MARGIN, KAPPA_UPPER_DIVISOR};
    use hsm_model::math::{Mat6, Vec6};
    let mut r = rng(43);
    let mut tightest: f64 = 0.0;
    for k in 0..3000 {
        let sigma: [f64; 6] = if k == 0 {
            // The extremal spectrum.
            let f2: f64 = 1.0;
            [f2 / 3.0, f2 / 6.0, f2 / 6.0, f2 / 6.0, f2 / 6.0, 1e-16].map(f64::sqrt)
        } else {
            std::array::from_fn(|_| 10f64.powf(rand::Rng::random_range(&mut r, -12.0..0.0)))
        };
        let m = random_orthogonal(&mut r)
            * Mat6::from_diagonal(&Vec6::from_column_slice(&sigma))
            * random_orthogonal(&mut r).transpose();
        let kappa = condition_number(&m);
        let f2 = m.norm_squared();
        let inv_det = 1.0 / m.determinant().abs();
        // Relative rounding of the determinant of such a matrix: up to ~kappa eps.
        let slack = 1.0 + 1e-6;
        let upper = f2 * f2 * f2 * inv_det / KAPPA_UPPER_DIVISOR;
        let lower = f2.sqrt() / (6f64.sqrt() * inv_det.powf(-1.0 / 6.0));
        if kappa < 1e12 {
            assert!(
                kappa <= upper * slack,
                "kappa {kappa:e} above its bound {upper:e}"
            );
            assert!(
                kappa * slack >= lower,
                "kappa {kappa:e} below its bound {lower:e}"
            );
        }
        if k > 0 {
            tightest = tightest.max(kappa / upper);
        } else {
            assert!(
                (kappa / upper - 1.0).abs() < 1e-6,
                "extremal: {kappa:e} of {upper:e}"
            );
        }
        let (regular, _) = bound_flags(f2, inv_det);
        assert_eq!(
            regular,
            f2 * f2 * f2 * inv_det <= KAPPA_UPPER_DIVISOR * (KAPPA_SINGULAR / BOUND_MARGIN)
        );
    }
    assert!(tightest < 1.0, "{tightest}");
}

/// The second tier's inverse ([`hsm_engines::fast::inverse_frobenius2`], Gauss-Jordan with partial
/// pivoting) gives the squared Frobenius norm of the library's LU inverse on random matrices
/// (entries of both signs and mixed scales, as in G) to 1e-14 kappa_F relative (both inverses
/// carry a relative error of about kappa eps), and None where a column is zero.
#[test]
fn gauss_jordan_inverse_norm_equals_the_lu_inverse() {
    use hsm_engines::fast::inverse_frobenius2;
    use hsm_model::math::Mat6;
    let mut r = rng(43);
    for k in 0..2000 {
        let scale = [1.0, 1.0, 1.0, 100.0, 100.0, 100.0];
        let rows: [[f64; 6]; 6] = std::array::from_fn(|_| {
            std::array::from_fn(|c| scale[(c + k) % 6] * rand::Rng::random_range(&mut r, -1.0..1.0))
        });
        let m = Mat6::from_fn(|i, c| rows[i][c]);
        let want = m
            .try_inverse()
            .expect("a random matrix is regular")
            .norm_squared();
        let got = inverse_frobenius2(&rows).expect("regular");
        let kappa_f = (m.norm_squared() * want).sqrt();
        assert!(
            (got / want - 1.0).abs() < 1e-14 * kappa_f,
            "matrix {k}: {got:e} vs {want:e}, kappa_F {kappa_f:e}"
        );
    }
    let mut rows = [[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]; 6];
    for (i, row) in rows.iter_mut().enumerate() {
        row[i] += 10.0;
        row[2] = 0.0;
    }
    assert_eq!(inverse_frobenius2(&rows), None);
}

/// The bench's worst f32 design (design 2142 of the seeded workload: two region poses at
/// kappa 2.3e4, whose EAF is a hundred times the region's mean): its conditioning bound
/// covers the 1.5e-3 an f32 engine gives there, the paper's optimum's stays far below 1e-3,
/// and f64's stays below the 1e-9 f64 engines are held to. An error beyond the tolerance is
/// excused on the ill-conditioned design only.
#[test]
fn conditioning_bound_excuses_only_ill_conditioned_designs() {
    use hsm_jobs::bench::{
        agreement_within, conditioning_bound, random_designs, F32_UNIT_ROUNDOFF, F64_UNIT_ROUNDOFF,
        SEED,
    };
    use hsm_model::design::Problem;
    let base = Problem::new(Design::paper_initial());
    let worst = random_designs(&base, 2143, SEED)[2142];
    let good = Design::paper_optimum();
    let bound = |d: &Design, u: f64| conditioning_bound(&base, d, u).expect("a finite GEAF");
    let (worst32, good32) = (
        bound(&worst, F32_UNIT_ROUNDOFF),
        bound(&good, F32_UNIT_ROUNDOFF),
    );
    assert!(
        (2e-3..3e-2).contains(&worst32),
        "ill-conditioned design: f32 bound {worst32:e}"
    );
    assert!(good32 < 1e-4, "paper optimum: f32 bound {good32:e}");
    let worst64 = bound(&worst, F64_UNIT_ROUNDOFF);
    assert!(worst64 < 1e-10, "f64 bound {worst64:e}");

    let designs = [worst, good];
    let exact = FastEngine::new().assess(&base, &designs).unwrap();
    // Both GEAFs off by 1.5e-3: beyond 1e-3 on both, excused on the ill-conditioned one only.
    let off = |scale: [f64; 2]| {
        let mut a = exact.clone();
        for (x, s) in a.iter_mut().zip(scale) {
            x.geaf.geaf *= s;
        }
        agreement_within(&base, &designs, &a, &exact, 1e-3, F32_UNIT_ROUNDOFF)
    };
    let both = off([1.0015, 1.0015]);
    assert_eq!(
        (both.beyond_tolerance, both.excused_by_conditioning),
        (2, 1),
        "{both:?}"
    );
    assert!(!both.geaf_agrees());
    assert!(
        (both.max_unexcused_rel_geaf_error / 1.5e-3 - 1.0).abs() < 1e-9,
        "{both:?}"
    );
    let worst_only = off([1.0015, 1.0]);
    assert!(worst_only.geaf_agrees(), "{worst_only:?}");
    assert_eq!(worst_only.excused_by_conditioning, 1);
    // Beyond its bound, not even the ill-conditioned design is excused.
    let far = off([1.0 + 2.0 * worst32, 1.0]);
    assert!(!far.geaf_agrees(), "{far:?}");
    // Within the tolerance nothing needs excusing.
    let near = off([1.0005, 0.9995]);
    assert_eq!(
        (near.beyond_tolerance, near.excused_by_conditioning),
        (0, 0)
    );
}
