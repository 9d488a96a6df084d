//! The reference model checked against itself and against independent facts: finite differences
//! of the forward kinematics for every column of E, IK/FK round trips, the determinant shortcut
//! against the SVD, symmetry, and the paper's ordering of the two designs.

use hsm_jobs::bench::random_designs;
use hsm_model::accuracy::{eaf, eaf_at, eaf_determinant, eaf_svd, EafMethod, PoseStatus};
use hsm_model::design::{Design, Problem};
use hsm_model::error_model::error_matrix;
use hsm_model::geometry::Geometry;
use hsm_model::kinematics::{forward, inverse, inverse_frame, ForwardOptions, Frame, Pose};
use hsm_model::math::{rot_z, rotation_log, Vec3, Vec6};
use hsm_model::region::Region;
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

fn poses_of(d: &Design) -> Vec<Pose> {
    let g = Geometry::from_design(d);
    let r = Region::new(&g, &Problem::new(*d).region).unwrap();
    let c = r.centre;
    vec![
        Pose::new(c.x, c.y, c.z, 0.0, 0.0, 0.0),
        Pose::from_degrees(30.0, -20.0, c.z + 20.0, 2.0, -3.0, 4.0),
        Pose::from_degrees(-45.0, 40.0, c.z - 45.0, -5.0, 5.0, -5.0),
        Pose::from_degrees(50.0, 50.0, c.z + 50.0, 5.0, 5.0, 5.0),
    ]
}

/// Apply a perturbation of size `h` to error source `k` (the column order of E).
fn perturbed(g: &Geometry, k: usize, h: f64) -> Geometry {
    let mut p = *g;
    match k {
        0..=5 => p.a0[k] += h * g.a[k], // slider at lambda + h along its rail
        6..=11 => p.l[k - 6] += h,
        12..=29 => p.bp[(k - 12) / 3][(k - 12) % 3] += h,
        _ => p.a0[(k - 30) / 3][(k - 30) % 3] += h,
    }
    p
}

fn twist(from: &Frame, to: &Frame) -> Vec6 {
    let dp = to.position - from.position;
    let w = rotation_log(&(to.rotation * from.rotation.transpose()));
    Vec6::new(dp.x, dp.y, dp.z, w.x, w.y, w.z)
}

/// Central differences of the forward kinematics at fixed actuator inputs: every one of the 48
/// columns of E. With h = 1e-3 mm the truncation error is O(h^2 |X'''|) and the round-off
/// O(eps |X| / h) ~ 1e-10 (measured worst: 1.5e-10 on position rows, 8e-13 per mm on angle
/// rows), so position rows (E ~ 1) must agree to 1e-8 absolute and angle rows (E ~ 4e-3 per
/// mm) to 1e-10 per mm: about 1e-8 relative, with a margin of ~60x over what is seen.
#[test]
fn error_matrix_matches_forward_kinematics_differences() {
    let h = 1e-3;
    let opts = ForwardOptions::default();
    let mut worst = [0.0f64; 2];
    for d in [Design::paper_initial(), Design::paper_optimum()] {
        let g = Geometry::from_design(&d);
        for pose in poses_of(&d) {
            let f0 = Frame::from(&pose);
            let sol = inverse(&g, &pose).unwrap();
            let e = error_matrix(&sol, &pose.position, &f0.rotation).unwrap();
            for k in 0..48 {
                let plus = forward(&perturbed(&g, k, h), &sol.lambda, &f0, &opts).unwrap();
                let minus = forward(&perturbed(&g, k, -h), &sol.lambda, &f0, &opts).unwrap();
                let fd = (twist(&f0, &plus) - twist(&f0, &minus)) / (2.0 * h);
                for r in 0..6 {
                    let err = (fd[r] - e[(r, k)]).abs();
                    let (tol, slot) = if r < 3 { (1e-8, 0) } else { (1e-10, 1) };
                    worst[slot] = worst[slot].max(err);
                    assert!(
                        err <= tol,
                        "pose {pose:?} E[{r}][{k}]: finite difference {} vs E {}, error {err:e}",
                        fd[r],
                        e[(r, k)]
                    );
                }
            }
        }
    }
    eprintln!(
        "worst finite-difference error: position rows {:e}, angle rows {:e}",
        worst[0], worst[1]
    );
}

#[test]
fn inverse_forward_round_trip() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
    for d in [Design::paper_initial(), Design::paper_optimum()] {
        let g = Geometry::from_design(&d);
        let c = Region::new(&g, &Problem::new(d).region).unwrap().centre;
        for _ in 0..200 {
            let pose = Pose::from_degrees(
                rng.random_range(-80.0..80.0),
                rng.random_range(-80.0..80.0),
                c.z + rng.random_range(-80.0..80.0),
                rng.random_range(-8.0..8.0),
                rng.random_range(-8.0..8.0),
                rng.random_range(-8.0..8.0),
            );
            let truth = Frame::from(&pose);
            let sol = inverse(&g, &pose).unwrap();
            // Start Newton from a guess 5 mm and 1 degree away.
            let guess = Frame {
                position: truth.position + Vec3::new(5.0, -5.0, 5.0),
                rotation: rot_z(1f64.to_radians()) * truth.rotation,
            };
            let f = forward(&g, &sol.lambda, &guess, &ForwardOptions::default()).unwrap();
            let t = twist(&truth, &f);
            assert!(
                t.amax() < 1e-9,
                "pose {pose:?}: forward kinematics off by {t:?}"
            );
            let back = inverse_frame(&g, &f).unwrap();
            for i in 0..6 {
                assert!((back.lambda[i] - sol.lambda[i]).abs() < 1e-9);
            }
        }
    }
}

#[test]
fn forward_kinematics_reports_non_convergence() {
    let g = Geometry::from_design(&Design::paper_initial());
    let sol = inverse(&g, &Pose::new(0.0, 0.0, 800.0, 0.0, 0.0, 0.0)).unwrap();
    let opts = ForwardOptions {
        max_iterations: 1,
        ..ForwardOptions::default()
    };
    let far = Frame::from(&Pose::new(100.0, 0.0, 900.0, 0.1, 0.0, 0.0));
    let err = forward(&g, &sol.lambda, &far, &opts).unwrap_err();
    assert!(err.to_string().contains("did not converge"), "{err}");
}

/// The shortcut EAF = prod sqrt(c_i^2 + 3) / |det G| equals the product of the singular values
/// of E to 1e-10 relative on thousands of random reachable poses of random designs.
#[test]
fn determinant_shortcut_equals_svd() {
    let base = Problem::new(Design::paper_initial());
    let designs = random_designs(&base, 400, 99);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
    let mut checked = 0;
    let mut worst = 0.0f64;
    for d in &designs {
        let g = Geometry::from_design(d);
        let Some(z) = g.z_limits() else { continue };
        for _ in 0..20 {
            let pose = Pose::from_degrees(
                rng.random_range(-100.0..100.0),
                rng.random_range(-100.0..100.0),
                rng.random_range(z.0..z.1),
                rng.random_range(-10.0..10.0),
                rng.random_range(-10.0..10.0),
                rng.random_range(-10.0..10.0),
            );
            let a = eaf_svd(&g, &pose);
            let b = eaf_determinant(&g, &pose);
            assert_eq!(a.status, b.status, "design {d:?} pose {pose:?}");
            if a.status == PoseStatus::Unreachable || a.status == PoseStatus::Singular {
                assert!(a.eaf.is_infinite() && b.eaf.is_infinite());
                continue;
            }
            let rel = (a.eaf - b.eaf).abs() / a.eaf;
            worst = worst.max(rel);
            assert!(
                rel <= 1e-10,
                "design {d:?} pose {pose:?}: SVD {} vs determinant {}, relative {rel:e}",
                a.eaf,
                b.eaf
            );
            checked += 1;
        }
    }
    eprintln!("{checked} reachable poses, worst relative difference {worst:e}");
    assert!(checked >= 3000, "only {checked} reachable poses checked");
}

/// Turning the whole pose by 120 degrees about z, (p, R) -> (Rz p, Rz R Rz^T), maps chain i onto
/// chain i + 2 of the same (3-fold symmetric) design: EAF is unchanged.
#[test]
fn eaf_is_invariant_under_120_degree_rotation() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
    for d in [Design::paper_initial(), Design::paper_optimum()] {
        let g = Geometry::from_design(&d);
        let c = Region::new(&g, &Problem::new(d).region).unwrap().centre;
        for _ in 0..100 {
            let pose = Pose::from_degrees(
                rng.random_range(-50.0..50.0),
                rng.random_range(-50.0..50.0),
                c.z + rng.random_range(-50.0..50.0),
                rng.random_range(-5.0..5.0),
                rng.random_range(-5.0..5.0),
                rng.random_range(-5.0..5.0),
            );
            let f = Frame::from(&pose);
            let base = eaf_at(&g, &f, EafMethod::Svd).eaf;
            for k in 1..3 {
                let rz = rot_z((120.0f64 * k as f64).to_radians());
                let turned = Frame {
                    position: rz * f.position,
                    rotation: rz * f.rotation * rz.transpose(),
                };
                let e = eaf_at(&g, &turned, EafMethod::Svd).eaf;
                assert!(
                    (e - base).abs() <= 1e-11 * base,
                    "{pose:?} turned {k}x120 deg: {e} vs {base}"
                );
            }
        }
    }
}

/// The centre's half (`region::centre_half_orientations`): at 1 to 6 levels, a prefix of the
/// orientations whose weights cover each of the centre's orientations exactly once, itself
/// or its mirror image (`mirror_orientation`): an orientation of weight 2 has its image
/// outside the prefix, one of weight 1 inside it; at three levels 18 of the 27.
#[test]
fn the_centres_half_orientations_cover_every_orientation_once() {
    use hsm_model::region::{centre_half_orientations, mirror_orientation};
    for n in 1..=6 {
        let half = centre_half_orientations(n);
        let nrot = n * n * n;
        assert!(half.len() <= nrot, "{n} levels");
        let mut covered = vec![0; nrot];
        for (r, &w) in half.iter().enumerate() {
            let image = mirror_orientation(r, n);
            assert_eq!(mirror_orientation(image, n), r);
            covered[r] += 1;
            match w {
                2 => {
                    assert!(image >= half.len(), "{n} levels, orientation {r}");
                    covered[image] += 1;
                }
                1 => assert!(image < half.len(), "{n} levels, orientation {r}"),
                _ => panic!("{n} levels, orientation {r}: weight {w}"),
            }
        }
        assert_eq!(covered, vec![1; nrot], "{n} levels");
        assert_eq!(half.iter().sum::<usize>(), nrot);
    }
    assert_eq!(centre_half_orientations(3).len(), 18);
}

/// The mirror y -> -y that lets the fast census evaluate five region points instead of nine
/// (`region::MIRROR_HALF`): on random designs across the bounds (and the paper's), every
/// region pose and its image (`mirror_point`, `mirror_orientation`: M OC and M R M) have the
/// same reference EAF (by the SVD), status and stroke verdict, travels permuted by
/// `mirror_chain`, and the same link clearances (which pair attains them may differ where
/// pairs tie); and the halves with their weights are the whole region.
#[test]
fn region_poses_and_their_mirror_images_are_alike() {
    use hsm_model::collision::{link_clearance, segment_distance};
    use hsm_model::geometry::mirror_chain;
    use hsm_model::region::{mirror_orientation, mirror_point, MIRROR_HALF};
    let m = hsm_model::math::Mat3::from_diagonal(&Vec3::new(1.0, -1.0, 1.0));
    let mut designs = random_designs(&Problem::new(Design::paper_initial()), 300, 41);
    designs.extend([Design::paper_initial(), Design::paper_optimum()]);
    let (mut checked, mut worst) = (0, 0.0f64);
    let mut statuses = std::collections::BTreeSet::new();
    for (n, d) in designs.iter().enumerate() {
        let g = Geometry::from_design(d);
        let spec = Problem::new(*d).region;
        let Some(region) = Region::new(&g, &spec) else {
            continue;
        };
        let nrot = spec.levels.pow(3);
        // Each region point is a half point or the image of one, once.
        let mut covered = [0; 9];
        for (k, w) in MIRROR_HALF {
            covered[k] += 1;
            if w == 2 {
                covered[mirror_point(k)] += 1;
            }
            assert_eq!(mirror_point(mirror_point(k)), k);
        }
        assert_eq!(covered, [1; 9]);
        for (p, pose) in region.poses.iter().enumerate() {
            let (k, r) = (p / nrot, p % nrot);
            let image = &region.poses[mirror_point(k) * nrot + mirror_orientation(r, spec.levels)];
            assert!(
                (image.position - m * pose.position).norm() < 1e-9,
                "design {n}"
            );
            assert!(
                (image.rotation() - m * pose.rotation() * m).norm() < 1e-12,
                "design {n}, orientation {r}"
            );
            let (a, b) = (
                eaf(&g, pose, EafMethod::Svd),
                eaf(&g, image, EafMethod::Svd),
            );
            assert_eq!(
                (a.status, a.in_stroke),
                (b.status, b.in_stroke),
                "design {n} pose {p}"
            );
            statuses.insert(format!("{:?}", a.status));
            if a.eaf.is_finite() {
                let e = (a.eaf - b.eaf).abs() / a.eaf;
                worst = worst.max(e);
                assert!(e < 1e-9, "design {n} pose {p}: EAF {} vs {}", a.eaf, b.eaf);
            } else {
                assert_eq!(a.eaf, b.eaf);
            }
            if let (Some(la), Some(lb)) = (a.lambda, b.lambda) {
                for i in 0..6 {
                    assert!(
                        (la[i] - lb[mirror_chain(i)]).abs() < 1e-9,
                        "design {n} pose {p}"
                    );
                }
                let (sa, sb) = (inverse(&g, pose).unwrap(), inverse(&g, image).unwrap());
                let (ca, cb) = (link_clearance(&g, &sa), link_clearance(&g, &sb));
                let slider = |k: usize| g.a0[k] + sb.lambda[k] * g.a[k];
                for (x, y, rail) in [
                    (ca.link_rail, cb.link_rail, true),
                    (ca.link_link, cb.link_link, false),
                ] {
                    assert!(
                        (x.distance - y.distance).abs() < 1e-9,
                        "design {n} pose {p}"
                    );
                    // The mirrored pair at the image is as far apart (the image's minimum may
                    // be held by another pair where pairs tie).
                    let (i, j) = (mirror_chain(x.first), mirror_chain(x.second));
                    let at = if rail {
                        segment_distance(&slider(i), &sb.b[i], &g.a0[j], &g.rail_end(j))
                    } else {
                        segment_distance(&slider(i), &sb.b[i], &slider(j), &sb.b[j])
                    };
                    assert!(
                        (at.distance - x.distance).abs() < 1e-9,
                        "design {n} pose {p}"
                    );
                }
            }
            checked += 1;
        }
    }
    eprintln!("{checked} poses and their images, worst EAF difference {worst:e}; {statuses:?}");
    assert!(checked > 50_000, "{checked}");
    assert!(statuses.len() >= 3, "{statuses:?}");
}

#[test]
fn optimum_is_more_accurate_than_initial_at_region_centre() {
    let at_centre = |d: Design| {
        let g = Geometry::from_design(&d);
        let c = Region::new(&g, &Problem::new(d).region).unwrap().centre;
        eaf_svd(&g, &Pose::new(c.x, c.y, c.z, 0.0, 0.0, 0.0)).eaf
    };
    let (ini, opt) = (
        at_centre(Design::paper_initial()),
        at_centre(Design::paper_optimum()),
    );
    assert!(opt < ini / 100.0, "optimum {opt:e} vs initial {ini:e}");
}

#[test]
fn unreachable_and_out_of_stroke_are_reported_not_nan() {
    let g = Geometry::from_design(&Design::paper_initial());
    let far = eaf_svd(&g, &Pose::new(0.0, 0.0, 5000.0, 0.0, 0.0, 0.0));
    assert_eq!(far.status, PoseStatus::Unreachable);
    assert!(far.eaf.is_infinite() && far.lambda.is_none());
    // Below z_min the sliders would have to go below lambda = 0.
    let low = eaf_svd(&g, &Pose::new(0.0, 0.0, 400.0, 0.0, 0.0, 0.0));
    assert_eq!(low.status, PoseStatus::OutOfStroke);
    assert!(low.eaf.is_finite() && !low.in_stroke);
}
