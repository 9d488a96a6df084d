//! The fast CPU engine against the f64 reference path: GEAF, census and violations of random
//! and paper designs; EAF and status of pose grids and pairs; every SIMD build of the kernel
//! against the portable one and the scalar path; 1 thread against 2.

use hsm_engines::engine::{assess_reference, Assessment, EafValue, Engine};
use hsm_engines::fast::{
    eval_pose, eval_pose_pivoting, region_census, Assessor, FastEngine, FlatGeometry, Kernel,
};
use hsm_jobs::bench::random_designs;
use hsm_model::accuracy::{eaf_svd, GeafResult, PoseStatus};
use hsm_model::constraints::Violation;
use hsm_model::design::{Design, Problem};
use hsm_model::geometry::Geometry;
use hsm_model::kinematics::Pose;
use hsm_model::region::Region;
use hsm_model::EafMethod;
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

/// Relative agreement required of EAF and GEAF.
const REL: f64 = 1e-10;

fn base() -> Problem {
    Problem::new(Design::paper_initial())
}

/// The random designs of the workload generator under several seeds, and the paper's designs.
fn designs(per_seed: usize) -> Vec<Design> {
    let mut d = vec![Design::paper_initial(), Design::paper_optimum()];
    for seed in [1, 2, 3, 20_011] {
        d.extend(random_designs(&base(), per_seed, seed));
    }
    d
}

fn rel_err(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(f64::MIN_POSITIVE)
}

/// Whether two values agree: both infinite, or finite within `REL`.
fn agree(a: f64, b: f64) -> bool {
    if a.is_infinite() || b.is_infinite() {
        a == b
    } else {
        rel_err(a, b) <= REL
    }
}

fn same_census(i: usize, fast: &GeafResult, reference: &GeafResult) {
    assert!(
        agree(fast.geaf, reference.geaf),
        "design {i}: GEAF fast {:e} vs reference {:e}, relative error {:e}",
        fast.geaf,
        reference.geaf,
        rel_err(fast.geaf, reference.geaf)
    );
    let counts = |g: &GeafResult| (g.poses, g.unreachable, g.out_of_stroke, g.singular);
    assert_eq!(
        counts(fast),
        counts(reference),
        "design {i}: census (poses, unreachable, out_of_stroke, singular) fast vs reference"
    );
    assert!(
        (fast.stroke_excess - reference.stroke_excess).abs() <= 1e-9,
        "design {i}: stroke excess fast {} vs reference {}",
        fast.stroke_excess,
        reference.stroke_excess
    );
}

/// Violations equal, their real-valued fields within 1e-9.
fn same_violations(i: usize, fast: &[Violation], reference: &[Violation]) {
    let names = |v: &[Violation]| v.iter().map(Violation::name).collect::<Vec<_>>();
    assert_eq!(
        names(fast),
        names(reference),
        "design {i}: violated constraints fast vs reference"
    );
    for (f, r) in fast.iter().zip(reference) {
        let close = match (f, r) {
            (
                Violation::Workspace {
                    poses: a,
                    unreachable: b,
                    out_of_stroke: c,
                    singular: d,
                    stroke_excess: e,
                },
                Violation::Workspace {
                    poses: a2,
                    unreachable: b2,
                    out_of_stroke: c2,
                    singular: d2,
                    stroke_excess: e2,
                },
            ) => (a, b, c, d) == (a2, b2, c2, d2) && (e - e2).abs() <= 1e-9,
            // The fast census measures segment distances by their quadratic form: exact to
            // ~1e-12 at a clearance limit, ~1e-5 mm absolute where segments nearly touch, so
            // which chains and pose hold the minimum may differ where the three-fold symmetric
            // chains tie to that accuracy: the distance must agree.
            (
                Violation::LinkInterference {
                    other,
                    clearance,
                    min,
                    ..
                },
                Violation::LinkInterference {
                    other: other2,
                    clearance: clearance2,
                    min: min2,
                    ..
                },
            ) => (other, min) == (other2, min2) && (clearance - clearance2).abs() <= 1e-4,
            _ => f == r,
        };
        assert!(close, "design {i}: violation fast {f:?} vs reference {r:?}");
    }
}

fn same_assessment(i: usize, fast: &Assessment, reference: &Assessment) {
    same_census(i, &fast.geaf, &reference.geaf);
    same_violations(i, &fast.violations, &reference.violations);
}

#[test]
fn assess_matches_the_reference_on_random_and_paper_designs() {
    let b = base();
    let ds = designs(500);
    assert!(ds.len() >= 2000);
    let fast = FastEngine::new().assess(&b, &ds).unwrap();
    assert_eq!(fast.len(), ds.len());
    let mut finite = 0;
    let mut worst = 0.0f64;
    for (i, (d, f)) in ds.iter().zip(&fast).enumerate() {
        let r = assess_reference(&b.with_design(*d), EafMethod::Svd);
        same_assessment(i, f, &r);
        if r.geaf.geaf.is_finite() {
            finite += 1;
            worst = worst.max(rel_err(f.geaf.geaf, r.geaf.geaf));
        }
    }
    eprintln!(
        "{finite} finite GEAF of {}, largest relative error {worst:e}",
        ds.len()
    );
    // The comparison must exercise finite GEAF and every census outcome.
    assert!(finite > ds.len() / 2, "only {finite} finite GEAF");
    assert!(
        fast.iter().any(|a| a.geaf.poses == 0),
        "no design without a region"
    );
    assert!(
        fast.iter().any(|a| a.geaf.unreachable > 0),
        "no unreachable pose"
    );
    assert!(fast.iter().any(|a| a.geaf.singular > 0), "no singular pose");
    assert!(
        fast.iter().any(|a| a.geaf.out_of_stroke > 0),
        "no out-of-stroke pose"
    );
}

/// Other region specs: fewer rotations than lanes, pose counts that are not whole batches.
#[test]
fn assess_matches_the_reference_for_other_regions() {
    for (levels, angle, half, height) in [
        (1, 0.0, 50.0, 1.0 / 3.0),
        (2, 3.0, 20.0, 0.5),
        (4, 8.0, 80.0, 0.2),
    ] {
        let mut b = base();
        b.region.levels = levels;
        b.region.angle = angle;
        b.region.half_x = half;
        b.region.half_z = half / 2.0;
        b.region.height_fraction = height;
        let ds = random_designs(&b, 60, levels as u64);
        let fast = FastEngine::new().assess(&b, &ds).unwrap();
        for (i, (d, f)) in ds.iter().zip(&fast).enumerate() {
            let r = assess_reference(&b.with_design(*d), EafMethod::Svd);
            if r.geaf.poses > 0 {
                assert_eq!(r.geaf.poses, 9 * levels.pow(3), "design {i}");
            }
            same_assessment(levels * 1000 + i, f, &r);
        }
    }
}

#[test]
fn paper_designs_reproduce_their_geaf() {
    let b = base();
    for (d, geaf) in [
        (Design::paper_initial(), 0.709e-5),
        (Design::paper_optimum(), 0.392e-7),
    ] {
        let f = &FastEngine::new().assess(&b, &[d]).unwrap()[0];
        assert!(f.feasible(), "{:?}", f.violations);
        assert!(rel_err(f.geaf.geaf, geaf) < 0.01, "GEAF {:e}", f.geaf.geaf);
    }
}

/// Poses of design `d`: its region poses (reachable), and random poses around the region
/// centre, of which many are out of stroke or unreachable.
fn poses_for(d: &Design, rng: &mut Xoshiro256PlusPlus, random: usize) -> Vec<Pose> {
    let g = Geometry::from_design(d);
    let (centre, mut poses) = match Region::new(&g, &base().region) {
        Some(r) => (r.centre, r.poses.into_iter().step_by(7).collect()),
        None => (hsm_model::math::Vec3::new(0.0, 0.0, 800.0), Vec::new()),
    };
    let a = 25f64.to_radians();
    for _ in 0..random {
        poses.push(Pose::new(
            centre.x + rng.random_range(-400.0..400.0),
            centre.y + rng.random_range(-400.0..400.0),
            centre.z + rng.random_range(-500.0..500.0),
            rng.random_range(-a..a),
            rng.random_range(-a..a),
            rng.random_range(-a..a),
        ));
    }
    poses
}

fn same_value(what: &str, i: usize, fast: &EafValue, reference: &EafValue) {
    assert_eq!(
        fast.status, reference.status,
        "{what} {i}: status fast {:?} vs reference {:?} (EAF {:e} vs {:e})",
        fast.status, reference.status, fast.eaf, reference.eaf
    );
    let ok = if reference.eaf.is_infinite() {
        fast.eaf.is_infinite()
    } else {
        rel_err(fast.eaf, reference.eaf) <= REL
    };
    assert!(
        ok,
        "{what} {i}: EAF fast {:e} vs reference {:e}, relative error {:e}",
        fast.eaf,
        reference.eaf,
        rel_err(fast.eaf, reference.eaf)
    );
}

#[test]
fn eaf_grid_and_pairs_match_the_reference() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
    let ds = random_designs(&base(), 40, 11);
    let engine = FastEngine::new();
    let mut statuses = std::collections::HashSet::new();
    let mut pair_designs = Vec::new();
    let mut pair_poses = Vec::new();
    for (k, d) in ds.iter().enumerate() {
        let poses = poses_for(d, &mut rng, 60);
        let g = Geometry::from_design(d);
        let reference: Vec<EafValue> = poses
            .iter()
            .map(|p| {
                let s = eaf_svd(&g, p);
                EafValue {
                    status: s.status,
                    eaf: s.eaf,
                }
            })
            .collect();
        let grid = engine.eaf_grid(&[*d], &poses).unwrap();
        for (j, (f, r)) in grid.iter().zip(&reference).enumerate() {
            same_value(&format!("grid: design {k}, pose"), j, f, r);
            statuses.insert(r.status);
        }
        pair_designs.extend(std::iter::repeat_n(*d, poses.len()));
        pair_poses.extend(poses);
    }
    for s in [
        PoseStatus::Ok,
        PoseStatus::OutOfStroke,
        PoseStatus::Unreachable,
    ] {
        assert!(statuses.contains(&s), "no {s:?} pose among the test poses");
    }
    let pairs = engine.eaf_pairs(&pair_designs, &pair_poses).unwrap();
    for (i, ((d, p), f)) in pair_designs.iter().zip(&pair_poses).zip(&pairs).enumerate() {
        let s = eaf_svd(&Geometry::from_design(d), p);
        let r = EafValue {
            status: s.status,
            eaf: s.eaf,
        };
        same_value("pair", i, f, &r);
    }
    // A grid of several designs is laid out design-major.
    let poses = &pair_poses[..50];
    let grid = engine.eaf_grid(&ds[..3], poses).unwrap();
    for (k, d) in ds[..3].iter().enumerate() {
        let one = engine.eaf_grid(&[*d], poses).unwrap();
        assert_eq!(&grid[k * poses.len()..(k + 1) * poses.len()], &one[..]);
    }
}

#[test]
fn every_kernel_build_equals_the_portable_one_and_the_scalar_path() {
    let b = base();
    let kernels = Kernel::available_kernels();
    eprintln!("kernel builds on this CPU: {kernels:?}");
    let ds = designs(100);
    let mut assessors: Vec<Assessor> = kernels.iter().map(|&k| Assessor::new(&b, k)).collect();
    for (i, d) in ds.iter().enumerate() {
        let g = Geometry::from_design(d);
        let scalar = region_census(&FlatGeometry::from_geometry(&g), &b, &g);
        for (k, a) in kernels.iter().zip(&mut assessors) {
            let c = a.census(d);
            assert_eq!(
                c.map(|c| c.geaf.to_bits()),
                scalar.map(|c| c.geaf.to_bits()),
                "design {i}: {} kernel GEAF {:?} vs scalar {:?}",
                k.name(),
                c.map(|c| c.geaf),
                scalar.map(|c| c.geaf)
            );
            assert_eq!(
                c,
                scalar,
                "design {i}: {} kernel census vs scalar",
                k.name()
            );
        }
        // The whole assessment, link clearances (region_links in each build) included.
        let first = assessors[0].assess(d);
        for (k, a) in kernels.iter().zip(&mut assessors).skip(1) {
            assert_eq!(a.assess(d), first, "design {i}: {} assessment", k.name());
        }
    }
    // Arbitrary poses (the eaf_grid path), lane by lane against the scalar eval_pose.
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
    for (i, d) in ds.iter().take(60).enumerate() {
        let g = FlatGeometry::new(d);
        let poses: Vec<_> = poses_for(d, &mut rng, 45)
            .iter()
            .map(|p| {
                let r = p.rotation();
                let rows = [0, 1, 2].map(|k| [r[(k, 0)], r[(k, 1)], r[(k, 2)]]);
                ([p.position.x, p.position.y, p.position.z], rows)
            })
            .collect();
        let scalar: Vec<_> = poses
            .iter()
            .map(|(oc, r)| {
                let rb = g
                    .bp
                    .map(|b| [0, 1, 2].map(|k| r[k][0] * b[0] + r[k][1] * b[1] + r[k][2] * b[2]));
                eval_pose(&g, oc, &rb)
            })
            .collect();
        for &k in &kernels {
            let mut out = vec![scalar[0]; poses.len()];
            hsm_engines::fast::kernel::eval_poses(k, &g, &poses, &mut out);
            for (j, (o, s)) in out.iter().zip(&scalar).enumerate() {
                assert!(
                    o.status == s.status
                        && o.in_stroke == s.in_stroke
                        && o.eaf.to_bits() == s.eaf.to_bits()
                        && o.stroke_excess.to_bits() == s.stroke_excess.to_bits(),
                    "design {i} pose {j}: {} kernel {o:?} vs scalar {s:?}",
                    k.name()
                );
            }
        }
    }
}

/// The census over the mirror half of the region (five points, the vertices counted twice:
/// `region::MIRROR_HALF`) against the kernel's own arithmetic at every one of the region's
/// poses in turn: the same counts and stroke excess, GEAF within `REL` (the sum's order and
/// the images' rounding, which ill-conditioned poses amplify to ~1e-12), on region shapes
/// with 1 to 4 levels.
#[test]
fn the_census_of_the_mirror_half_is_that_of_the_whole_region() {
    use hsm_engines::fast::region_rotations;
    use hsm_model::region::{centre_height, region_points};
    let (mut finite, mut worst) = (0, 0.0f64);
    for (levels, angle, half) in [
        (3, 5.0, 50.0),
        (1, 0.0, 50.0),
        (2, 3.0, 20.0),
        (4, 8.0, 80.0),
    ] {
        let mut b = base();
        b.region.levels = levels;
        b.region.angle = angle;
        b.region.half_y = half;
        let mut ds = random_designs(&b, 300, 7 + levels as u64);
        ds.push(Design::paper_optimum());
        let rotations = region_rotations(&b.region);
        let mut a = Assessor::new(&b, Kernel::detect());
        for (n, d) in ds.iter().enumerate() {
            let g = Geometry::from_design(d);
            let flat = FlatGeometry::from_geometry(&g);
            let got = a.census(d);
            let want = g.z_limits().map(|z| {
                let centre = hsm_model::math::Vec3::new(0.0, 0.0, centre_height(z, &b.region));
                let mut acc = GeafResult::empty();
                for pt in region_points(centre, &b.region) {
                    for r in &rotations {
                        let rb = flat.bp.map(|v| {
                            [0, 1, 2].map(|k| r[k][0] * v[0] + r[k][1] * v[1] + r[k][2] * v[2])
                        });
                        let e = eval_pose(&flat, &[pt.x, pt.y, pt.z], &rb);
                        acc.record(e.status, e.in_stroke, e.stroke_excess, e.eaf);
                    }
                }
                acc.finish()
            });
            let (Some(got), Some(want)) = (got, want) else {
                assert_eq!(got.is_some(), want.is_some(), "design {n}");
                continue;
            };
            let counts = |c: &GeafResult| (c.poses, c.unreachable, c.out_of_stroke, c.singular);
            assert_eq!(counts(&got), counts(&want), "levels {levels}, design {n}");
            assert!(
                (got.stroke_excess - want.stroke_excess).abs() <= 1e-9,
                "levels {levels}, design {n}"
            );
            if want.geaf.is_finite() {
                finite += 1;
                worst = worst.max(rel_err(got.geaf, want.geaf));
                assert!(
                    rel_err(got.geaf, want.geaf) <= REL,
                    "levels {levels}, design {n}: {got:?} vs {want:?}"
                );
            } else {
                assert_eq!(got.geaf, want.geaf, "levels {levels}, design {n}");
            }
        }
    }
    eprintln!("{finite} finite GEAF, largest relative difference {worst:e}");
    assert!(finite > 600, "{finite}");
}

/// A degenerate geometry, every chain in the yz plane, so that column 0 of G is zero: the
/// force block of the Schur determinant is singular, so it cannot be trusted, and every kernel
/// falls back to the pivoting elimination, which finds the pose singular.
#[test]
fn kernels_fall_back_to_pivoting_where_the_schur_determinant_fails() {
    let s = (0.3f64).hypot(0.95);
    let bp = [-150.0, -90.0, -30.0, 30.0, 90.0, 150.0].map(|y| [0.0, y, 0.0]);
    let g = FlatGeometry {
        a0: [-500.0, -300.0, -100.0, 100.0, 300.0, 500.0].map(|y| [0.0, y, 0.0]),
        a: [[0.0, -0.3 / s, 0.95 / s]; 6],
        bp,
        l: 1000.0,
        lambda_max: 800.0,
        platform_length: hsm_engines::fast::platform_length(&bp),
    };
    let poses: Vec<_> = (0..11)
        .map(|k| {
            let eye = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
            ([0.0, 10.0 * k as f64, 700.0 + 20.0 * k as f64], eye)
        })
        .collect();
    for (oc, _) in &poses {
        let e = eval_pose(&g, oc, &g.bp);
        assert_eq!(e.status, PoseStatus::Singular, "{e:?}");
        assert_eq!(e, eval_pose_pivoting(&g, oc, &g.bp));
    }
    for k in Kernel::available_kernels() {
        let mut out = vec![eval_pose(&g, &poses[0].0, &g.bp); poses.len()];
        hsm_engines::fast::kernel::eval_poses(k, &g, &poses, &mut out);
        for (j, o) in out.iter().enumerate() {
            assert_eq!(
                o.status,
                PoseStatus::Singular,
                "{} kernel, pose {j}: {o:?}",
                k.name()
            );
            assert!(o.eaf.is_infinite());
        }
    }
}

#[test]
fn every_kernel_build_gives_the_same_engine_results() {
    let b = base();
    let ds = designs(60);
    let portable = FastEngine::new()
        .with_kernel(Kernel::Portable)
        .unwrap()
        .assess(&b, &ds)
        .unwrap();
    for k in Kernel::available_kernels() {
        let e = FastEngine::new().with_kernel(k).unwrap();
        assert_eq!(e.kernel(), k);
        assert_eq!(e.assess(&b, &ds).unwrap(), portable, "{} kernel", k.name());
    }
    for k in Kernel::ALL {
        assert_eq!(FastEngine::new().with_kernel(k).is_ok(), k.available());
    }
}

#[test]
fn one_and_two_threads_give_identical_results() {
    let b = base();
    let ds = designs(250);
    let one = FastEngine::with_threads(1).unwrap();
    let two = FastEngine::with_threads(2).unwrap();
    let a1 = one.assess(&b, &ds).unwrap();
    let a2 = two.assess(&b, &ds).unwrap();
    for (i, (x, y)) in a1.iter().zip(&a2).enumerate() {
        assert_eq!(x, y, "design {i}: 1 thread vs 2 threads");
        assert_eq!(x.geaf.geaf.to_bits(), y.geaf.geaf.to_bits(), "design {i}");
    }
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
    let poses = poses_for(&ds[0], &mut rng, 300);
    let g1 = one.eaf_grid(&ds[..20], &poses).unwrap();
    let g2 = two.eaf_grid(&ds[..20], &poses).unwrap();
    assert_eq!(g1, g2, "eaf_grid: 1 thread vs 2 threads");
    let many: Vec<Design> = ds.iter().copied().cycle().take(poses.len()).collect();
    assert_eq!(
        one.eaf_pairs(&many, &poses).unwrap(),
        two.eaf_pairs(&many, &poses).unwrap(),
        "eaf_pairs: 1 thread vs 2 threads"
    );
}

/// The link rule's inputs for each of [`designs`]`(60)` that has a region: its index, geometry,
/// region, flat geometry and region points (one per block of `rotations` poses).
fn link_rule_cases(
    b: &Problem,
    rotations: usize,
) -> impl Iterator<Item = (usize, Geometry, Region, FlatGeometry, Vec<[f64; 3]>)> + '_ {
    designs(60)
        .into_iter()
        .enumerate()
        .filter_map(move |(n, d)| {
            let g = Geometry::from_design(&d);
            let region = Region::new(&g, &b.region)?;
            let flat = FlatGeometry::from_geometry(&g);
            let points = region
                .poses
                .iter()
                .step_by(rotations)
                .map(|p| [p.position.x, p.position.y, p.position.z])
                .collect();
            Some((n, g, region, flat, points))
        })
}

/// The fast link rule ([`region_links_in`], every kernel build) against the reference
/// `region_link_clearance` (every pair measured at every pose by the exact segment distance):
/// below the limit the same minimum (its square to 1e-9 (1 + d^2) mm^2: the quadratic form of
/// the fast rule loses digits where links nearly touch), at a pose and pair that attain it
/// (exact ties may be broken differently); otherwise the limit itself. Limits from the rule's 50 mm to
/// infinity, so that the pruning by boxes and by the running minimum is exercised both ways.
/// Every build gives the portable build's result bit for bit, with the sliders' travels of its
/// own kinematics or of the census.
#[test]
fn region_links_equal_the_reference_below_the_limit() {
    use hsm_engines::fast::kernel::census_keeping_travel;
    use hsm_engines::fast::{region_links_in, region_rotations, LinkScratch, RegionTables};
    use hsm_model::collision::{region_link_clearance, segment_distance, Clearance};
    use hsm_model::kinematics::inverse;
    let b = base();
    let rotations = region_rotations(&b.region);
    let kernels = Kernel::available_kernels();
    let mut scratch = LinkScratch::default();
    let (mut below_seen, mut limit_seen) = (0, 0);
    for (n, g, region, flat, points) in link_rule_cases(&b, rotations.len()) {
        let want = region_link_clearance(&g, &region);
        let mut tables = RegionTables::new(&rotations, points.len());
        // Fixed limits, and limits just above each reference minimum (where the capsules'
        // bound must hold at the very rotation that attains it).
        let near = [want.link_rail.distance, want.link_link.distance]
            .into_iter()
            .filter(|d| d.is_finite())
            .flat_map(|d| [1.01 * d, 1.05 * d, 1.2 * d]);
        for below in [50.0, 150.0, 400.0, 1000.0, f64::INFINITY]
            .into_iter()
            .chain(near)
        {
            let got = region_links_in(
                Kernel::Portable,
                &flat,
                &points,
                &rotations,
                below,
                None,
                &mut scratch,
            );
            for &k in &kernels {
                let other =
                    region_links_in(k, &flat, &points, &rotations, below, None, &mut scratch);
                assert_eq!(other, got, "design {n}, limit {below}: {} build", k.name());
                // With the sliders' travels from the census instead of its own kinematics.
                census_keeping_travel(k, &flat, &mut tables, &points);
                let shared = region_links_in(
                    k,
                    &flat,
                    &points,
                    &rotations,
                    below,
                    Some(&tables),
                    &mut scratch,
                );
                assert_eq!(
                    shared,
                    got,
                    "design {n}, limit {below}: {} build, census travels",
                    k.name()
                );
            }
            assert_eq!(got.unreachable, want.unreachable, "design {n}");
            let first_reachable = region.poses.iter().position(|p| inverse(&g, p).is_ok());
            let pose_distance = |pose: usize, c: &Clearance, rail: bool| {
                let sol = inverse(&g, &region.poses[pose]).expect("a reachable pose");
                let (i, j) = (c.first, c.second);
                let slider = |k: usize| g.a0[k] + sol.lambda[k] * g.a[k];
                if rail {
                    let end = g.a0[j] + g.lambda_max * g.a[j];
                    segment_distance(&slider(i), &sol.b[i], &g.a0[j], &end).distance
                } else {
                    segment_distance(&slider(i), &sol.b[i], &slider(j), &sol.b[j]).distance
                }
            };
            for (what, rail, x, y, pose) in [
                (
                    "link-rail",
                    true,
                    want.link_rail,
                    got.link_rail,
                    got.link_rail_pose,
                ),
                (
                    "link-link",
                    false,
                    want.link_link,
                    got.link_link,
                    got.link_link_pose,
                ),
            ] {
                if x.distance < below {
                    below_seen += 1;
                    let close = |a: f64, b: f64| (a * a - b * b).abs() <= 1e-9 * (1.0 + a * a);
                    assert!(
                        close(x.distance, y.distance),
                        "design {n}, limit {below}, {what}: reference {x:?}, fast {y:?}"
                    );
                    let at = pose_distance(pose, &y, rail);
                    assert!(
                        close(at, y.distance),
                        "design {n}, limit {below}, {what}: fast {y:?} at pose {pose}, where that pair is {at}"
                    );
                } else {
                    limit_seen += 1;
                    assert_eq!(y.distance, below, "design {n}, {what}: reference {x:?}");
                    // The limit is what the first reachable pose measures, and no later pose
                    // comes closer.
                    assert_eq!(
                        Some(pose),
                        first_reachable,
                        "design {n}, limit {below}, {what}: the limit at pose {pose}"
                    );
                }
            }
        }
    }
    assert!(
        below_seen > 200 && limit_seen > 200,
        "{below_seen} measured, {limit_seen} at the limit"
    );
}

/// The link rule on the census's tables of the region's mirror half, where the centre takes
/// only its half of the orientations (`region::centre_half_orientations`: the fast engine's
/// layout), against the rule on the same five points at every orientation with its own
/// kinematics: the same smallest distances (to 1e-9 relative: the mirror images' rounding)
/// at every limit, at poses of the tables. Some minima at the centre are seen.
#[test]
fn region_links_on_the_centres_half_equal_those_on_every_orientation() {
    use hsm_engines::fast::kernel::census_keeping_travel;
    use hsm_engines::fast::{region_links_in, region_rotations, LinkScratch, RegionTables};
    use hsm_model::region::MIRROR_HALF;
    use hsm_model::region::{centre_half_orientations, mirror_half_points};
    let b = base();
    let rotations = region_rotations(&b.region);
    let nrot = rotations.len();
    let centre = centre_half_orientations(b.region.levels);
    let mut tables = RegionTables::weighted(&rotations, &MIRROR_HALF.map(|(_, w)| w), &centre);
    let mut scratch = LinkScratch::default();
    let (mut compared, mut at_centre) = (0, 0);
    for (n, _, region, flat, _) in link_rule_cases(&b, nrot) {
        let half: Vec<[f64; 3]> = mirror_half_points(region.centre, &b.region)
            .iter()
            .map(|p| [p.x, p.y, p.z])
            .collect();
        census_keeping_travel(Kernel::detect(), &flat, &mut tables, &half);
        for below in [50.0, 150.0, 400.0, f64::INFINITY] {
            let all = region_links_in(
                Kernel::detect(),
                &flat,
                &half,
                &rotations,
                below,
                None,
                &mut scratch,
            );
            let got = region_links_in(
                Kernel::detect(),
                &flat,
                &half,
                &rotations,
                below,
                Some(&tables),
                &mut scratch,
            );
            for (x, y, pose_x, pose_y) in [
                (
                    all.link_rail,
                    got.link_rail,
                    all.link_rail_pose,
                    got.link_rail_pose,
                ),
                (
                    all.link_link,
                    got.link_link,
                    all.link_link_pose,
                    got.link_link_pose,
                ),
            ] {
                assert!(
                    (x.distance - y.distance).abs() <= 1e-9 * (1.0 + x.distance),
                    "design {n}, limit {below}: {} vs {}",
                    x.distance,
                    y.distance
                );
                compared += 1;
                // A pose at the centre is one of its half's (the others are never measured);
                // which pose attains a minimum may differ where poses tie to rounding (mirror
                // images, and others: design 188 ties a centre pose with a vertex's).
                if pose_y < nrot {
                    assert!(
                        pose_y < centre.len(),
                        "design {n}, limit {below}: pose {pose_y}"
                    );
                }
                at_centre += usize::from(pose_x < nrot && x.distance < below);
            }
        }
    }
    assert!(
        compared > 100 && at_centre > 0,
        "{compared} compared, {at_centre} at the centre"
    );
}

/// The bound the link rule's pruning rests on: at every rotation of a region point, link i's
/// slider and platform joint (by the model's inverse kinematics) lie within its capsule's
/// radius of the capsule's two ends, so every point of the link lies within the radius of the
/// capsule's segment. (The rule builds capsules only for the links of the pairs its region
/// boxes leave, so it runs here at a limit no pair is beyond: every link's.)
#[test]
fn link_capsules_hold_at_every_rotation_of_their_point() {
    use hsm_engines::fast::{region_links_in, region_rotations, LinkScratch};
    use hsm_model::kinematics::inverse;
    let b = base();
    let rotations = region_rotations(&b.region);
    let mut scratch = LinkScratch::default();
    let (mut checked, mut capsules) = (0, 0);
    for (n, g, region, flat, points) in link_rule_cases(&b, rotations.len()) {
        region_links_in(
            Kernel::Portable,
            &flat,
            &points,
            &rotations,
            1e5,
            None,
            &mut scratch,
        );
        for k in 0..points.len() {
            let poses = &region.poses[k * rotations.len()..][..rotations.len()];
            let sols: Vec<_> = poses.iter().map(|p| inverse(&g, p)).collect();
            if sols.iter().any(|s| s.is_err()) {
                continue; // a chain without a root at some rotation: its capsule is partial
            }
            for i in 0..6 {
                let c = scratch
                    .capsule(i, k)
                    .expect("every chain has a root at this point");
                let mut far: f64 = 0.0;
                for sol in sols.iter().flatten() {
                    let slider = g.a0[i] + sol.lambda[i] * g.a[i];
                    let dist = |p: &hsm_model::math::Vec3, q: &[f64; 3]| {
                        ((p.x - q[0]).powi(2) + (p.y - q[1]).powi(2) + (p.z - q[2]).powi(2)).sqrt()
                    };
                    let e = dist(&slider, &c.s).max(dist(&sol.b[i], &c.b));
                    assert!(
                        e <= c.radius + 1e-9,
                        "design {n}, point {k}, link {i}: {e} mm from its capsule of radius {}",
                        c.radius
                    );
                    far = far.max(e);
                    checked += 1;
                }
                // And no looser than it must be: some rotation reaches it.
                assert!(
                    far >= c.radius - 1e-9,
                    "design {n}, point {k}, link {i}: radius {} but every position within {far}",
                    c.radius
                );
                capsules += 1;
            }
        }
    }
    assert!(
        checked > 10_000 && capsules > 500,
        "{checked} positions, {capsules} capsules"
    );
}

/// The lines' test the capsules take first ([`hsm_engines::fast::links::lines_apart`]) never
/// says apart where the segments are within the gap (by the exact segment distance, to
/// rounding of 1e-9 of their size), on
/// random segments and on nearly parallel ones side by side (down to angles of 1e-11), and it
/// decides
/// some of each kind.
#[test]
fn lines_apart_only_where_the_segments_are() {
    use hsm_engines::fast::links::lines_apart;
    use hsm_model::collision::segment_distance_flat;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
    let mut point = |r: f64| -> [f64; 3] { std::array::from_fn(|_| rng.random_range(-r..r)) };
    let (mut apart, mut near_parallel_apart, mut cases) = (0, 0, 0);
    for n in 0..200_000 {
        let (p0, p1) = (point(500.0), point(500.0));
        // Every fourth pair nearly parallel and side by side (their closest points inside
        // both, where the lines are as far apart as the segments): q1 - q0 along p1 - p0,
        // turned by 10^-k.
        let (q0, q1) = if n % 4 == 0 {
            let tilt = 10f64.powi(-(n / 4 % 12));
            let (off, e) = (point(50.0), point(1.0));
            let q0: [f64; 3] = std::array::from_fn(|c| p0[c] + 0.1 * (p1[c] - p0[c]) + off[c]);
            let q1 = std::array::from_fn(|c| q0[c] + 0.7 * (p1[c] - p0[c]) + tilt * 300.0 * e[c]);
            (q0, q1)
        } else {
            (point(500.0), point(500.0))
        };
        let exact = segment_distance_flat(&p0, &p1, &q0, &q1).distance;
        // The rounding the test may carry (the slack of the capsules' test is 1e3 times more).
        let norm = |a: &[f64; 3], b: &[f64; 3]| {
            ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
        };
        let rounding = 1e-9 * (norm(&p0, &q0) + norm(&p0, &p1) + norm(&q0, &q1));
        // Gaps below the segments' distance, which the lines may decide, and beyond it (by
        // ten times the rounding), which they must not.
        let beyond = exact + 10.0 * rounding;
        for gap in [0.0, 1.0, 30.0, 0.5 * exact, 0.999 * exact, exact, beyond] {
            cases += 1;
            if lines_apart(&p0, &p1, &q0, &q1, gap) {
                assert!(
                    exact > gap - rounding,
                    "case {n}: lines apart by more than {gap} but segments {exact} apart"
                );
                apart += 1;
                near_parallel_apart += usize::from(n % 4 == 0);
            }
        }
    }
    assert!(
        apart > cases / 10 && near_parallel_apart > 1_000,
        "{apart} of {cases} decided, {near_parallel_apart} nearly parallel"
    );
}

/// The static constraints with one measure buffer reused from design to design (the fast
/// engine's [`static_violations_with`]) give, design after design, what a fresh buffer gives:
/// the same violations, and exactly [`STATIC_MEASURES`] measures each (its capacity, so the
/// buffer never grows).
#[test]
fn static_violations_with_a_reused_buffer_equal_fresh_ones() {
    use hsm_model::constraints::{
        static_measures, static_violations, static_violations_with, STATIC_MEASURES,
    };
    let b = base();
    let mut buffer = Vec::new();
    let mut violated = 0;
    for d in random_designs(&b, 2_000, 7) {
        let (p, g) = (b.with_design(d), Geometry::from_design(&d));
        let fresh = static_violations(&p, &g);
        assert_eq!(static_violations_with(&p, &g, &mut buffer), fresh);
        assert_eq!(buffer.len(), STATIC_MEASURES);
        assert_eq!(static_measures(&p, &g).len(), STATIC_MEASURES);
        violated += usize::from(!fresh.is_empty());
    }
    // Both kinds of design were seen.
    assert!(
        violated > 100 && violated < 1_900,
        "{violated} of 2000 violate a static constraint"
    );
}
