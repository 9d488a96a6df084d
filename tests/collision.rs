//! The collision rules: exact segment-to-segment distance against dense sampling, and the
//! actuator spacing and link interference numbers of the paper designs (docs/model.md,
//! Constraints).

use hsm_model::collision::{
    actuator_spacing, link_clearance, region_link_clearance, segment_distance, Closest,
};
use hsm_model::design::Problem;
use hsm_model::geometry::Geometry;
use hsm_model::kinematics::inverse;
use hsm_model::math::Vec3;
use hsm_model::region::Region;
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::path::Path;

/// Smallest distance over an n x n grid of parameters of both segments, refined twice around
/// the best grid point; returns it with the grid spacing (in length) of the last level.
fn sampled(p0: &Vec3, p1: &Vec3, q0: &Vec3, q1: &Vec3) -> (f64, f64) {
    let n = 201;
    let (mut s_lo, mut s_hi, mut t_lo, mut t_hi) = (0.0f64, 1.0f64, 0.0f64, 1.0f64);
    let mut best = f64::INFINITY;
    let mut spacing = 0.0;
    for _level in 0..3 {
        let (mut bs, mut bt) = (0.0, 0.0);
        let hs = (s_hi - s_lo) / (n - 1) as f64;
        let ht = (t_hi - t_lo) / (n - 1) as f64;
        for a in 0..n {
            let s = s_lo + hs * a as f64;
            let x = p0 + s * (p1 - p0);
            for b in 0..n {
                let t = t_lo + ht * b as f64;
                let d = (x - (q0 + t * (q1 - q0))).norm();
                if d < best {
                    best = d;
                    bs = s;
                    bt = t;
                }
            }
        }
        spacing = hs * (p1 - p0).norm() + ht * (q1 - q0).norm();
        s_lo = (bs - 4.0 * hs).max(0.0);
        s_hi = (bs + 4.0 * hs).min(1.0);
        t_lo = (bt - 4.0 * ht).max(0.0);
        t_hi = (bt + 4.0 * ht).min(1.0);
    }
    (best, spacing)
}

fn check(p0: Vec3, p1: Vec3, q0: Vec3, q1: Vec3, what: &str) -> Closest {
    let c = segment_distance(&p0, &p1, &q0, &q1);
    let x = p0 + c.s * (p1 - p0);
    let y = q0 + c.t * (q1 - q0);
    assert!(
        (0.0..=1.0).contains(&c.s) && (0.0..=1.0).contains(&c.t),
        "{what}: {c:?}"
    );
    assert!(
        ((x - y).norm() - c.distance).abs() <= 1e-9 * (1.0 + c.distance),
        "{what}: the closest points are {} apart, not {}",
        (x - y).norm(),
        c.distance
    );
    let (s, spacing) = sampled(&p0, &p1, &q0, &q1);
    // Sampling only finds pairs of points on the segments: never below the exact minimum...
    assert!(
        c.distance <= s + 1e-9 * (1.0 + s),
        "{what}: exact {} above a sampled pair {s}",
        c.distance
    );
    // ... and the refined grid comes within its spacing of it (the distance is 1-Lipschitz).
    // Crossing and touching segments have a kink at their minimum, so the grid's bound is used
    // rather than a fixed tolerance.
    assert!(
        s - c.distance <= spacing + 1e-9,
        "{what}: exact {} vs sampled {s} (spacing {spacing})",
        c.distance
    );
    // Symmetric in the two segments and in the direction of each.
    for (a0, a1, b0, b1) in [(q0, q1, p0, p1), (p1, p0, q1, q0)] {
        let d = segment_distance(&a0, &a1, &b0, &b1).distance;
        assert!(
            (d - c.distance).abs() <= 1e-9 * (1.0 + d),
            "{what}: {d} vs {}",
            c.distance
        );
    }
    c
}

fn v(rng: &mut Xoshiro256PlusPlus, scale: f64) -> Vec3 {
    Vec3::new(
        rng.random_range(-scale..scale),
        rng.random_range(-scale..scale),
        rng.random_range(-scale..scale),
    )
}

#[test]
fn random_segments_match_dense_sampling() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
    for k in 0..60 {
        let (p0, p1, q0, q1) = (
            v(&mut rng, 100.0),
            v(&mut rng, 100.0),
            v(&mut rng, 100.0),
            v(&mut rng, 100.0),
        );
        check(p0, p1, q0, q1, &format!("random {k}"));
    }
}

#[test]
fn parallel_segments() {
    let x = Vec3::x();
    let off = Vec3::new(0.0, 3.0, 4.0);
    // Overlapping: the perpendicular offset.
    let c = check(
        Vec3::zeros(),
        10.0 * x,
        off + 2.0 * x,
        off + 20.0 * x,
        "overlapping",
    );
    assert!((c.distance - 5.0).abs() < 1e-12, "{c:?}");
    // Disjoint along the axis: offset and gap.
    let c = check(
        Vec3::zeros(),
        10.0 * x,
        off + 22.0 * x,
        off + 30.0 * x,
        "gap",
    );
    assert!(
        (c.distance - (25.0f64 + 144.0).sqrt()).abs() < 1e-12,
        "{c:?}"
    );
    // Antiparallel, collinear, overlapping: they touch.
    let c = check(Vec3::zeros(), 10.0 * x, 15.0 * x, 5.0 * x, "collinear");
    assert!(c.distance.abs() < 1e-12, "{c:?}");
    // Nearly parallel.
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(12);
    for k in 0..20 {
        let d = v(&mut rng, 100.0);
        let e = d + v(&mut rng, 1e-7);
        let p0 = v(&mut rng, 100.0);
        let q0 = p0 + v(&mut rng, 20.0);
        check(p0, p0 + d, q0, q0 + e, &format!("nearly parallel {k}"));
    }
}

#[test]
fn crossing_and_touching_segments() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(13);
    for k in 0..20 {
        // Two segments through a common point at random parameters: distance 0.
        let x = v(&mut rng, 100.0);
        let (d, e) = (v(&mut rng, 100.0), v(&mut rng, 100.0));
        let (s, t) = (rng.random_range(0.0..1.0), rng.random_range(0.0..1.0));
        let c = check(
            x - s * d,
            x + (1.0 - s) * d,
            x - t * e,
            x + (1.0 - t) * e,
            &format!("crossing {k}"),
        );
        assert!(c.distance < 1e-10, "crossing {k}: {c:?}");
        // An end point of one on the other (a T): distance 0.
        let c = check(x - s * d, x + (1.0 - s) * d, x, x + e, &format!("T {k}"));
        assert!(c.distance < 1e-10, "T {k}: {c:?}");
        // End to end.
        let c = check(x - d, x, x, x + e, &format!("end to end {k}"));
        assert!(c.distance < 1e-12, "end to end {k}: {c:?}");
    }
    // Skew lines whose closest points lie inside both: the common perpendicular.
    let c = check(
        Vec3::new(-5.0, 0.0, 0.0),
        Vec3::new(5.0, 0.0, 0.0),
        Vec3::new(0.0, -5.0, 2.0),
        Vec3::new(0.0, 5.0, 2.0),
        "skew",
    );
    assert!(
        (c.distance - 2.0).abs() < 1e-12 && (c.s - 0.5).abs() < 1e-12,
        "{c:?}"
    );
}

#[test]
fn zero_length_segments() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(14);
    for k in 0..20 {
        let (p, q0, q1) = (v(&mut rng, 100.0), v(&mut rng, 100.0), v(&mut rng, 100.0));
        check(p, p, q0, q1, &format!("point-segment {k}"));
        check(q0, q1, p, p, &format!("segment-point {k}"));
        let q = v(&mut rng, 100.0);
        let c = check(p, p, q, q, &format!("point-point {k}"));
        assert!((c.distance - (p - q).norm()).abs() < 1e-12);
    }
}

fn problem(name: &str) -> Problem {
    Problem::load(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("data")
            .join(name),
    )
    .unwrap()
}

/// (rail gap, link-to-rail, link-to-link) of a design file's problem, rounded to 0.1 mm.
fn clearances(p: &Problem) -> (f64, f64, f64) {
    let g = Geometry::from_design(&p.design);
    let region = Region::new(&g, &p.region).expect("a region");
    let r = region_link_clearance(&g, &region);
    assert_eq!(r.unreachable, 0);
    let round = |x: f64| (x * 10.0).round() / 10.0;
    (
        round(actuator_spacing(&g).distance),
        round(r.link_rail.distance),
        round(r.link_link.distance),
    )
}

#[test]
fn paper_designs_have_the_clearances_of_model_md() {
    assert_eq!(
        clearances(&problem("paper_initial.toml")),
        (220.0, 200.1, 103.1)
    );
    assert_eq!(
        clearances(&problem("paper_optimum.toml")),
        (188.9, 207.4, 157.9)
    );
}

#[test]
fn rails_of_a_pair_cross_at_h_150_alpha_minus_40() {
    let mut p = problem("paper_optimum.toml");
    p.design.h = 150.0;
    p.design.alpha = (-40.0f64).to_radians();
    let g = Geometry::from_design(&p.design);
    let c = actuator_spacing(&g);
    assert!(c.distance < 1e-9, "{c:?}");
    // The two rails of one pair.
    assert_eq!(c.first / 2, c.second / 2, "{c:?}");
    // They meet inside the stroke: the closest point on the rail is strictly inside.
    let k = segment_distance(
        &g.a0[c.first],
        &g.rail_end(c.first),
        &g.a0[c.second],
        &g.rail_end(c.second),
    );
    let lambda = k.s * g.lambda_max;
    assert!(lambda > 0.0 && lambda < g.lambda_max, "lambda {lambda}");
}

#[test]
fn pose_clearance_is_the_minimum_over_its_pairs() {
    // At the centre pose of the paper optimum, recompute the two measures pair by pair.
    let p = problem("paper_optimum.toml");
    let g = Geometry::from_design(&p.design);
    let region = Region::new(&g, &p.region).unwrap();
    let pose = region.poses[0];
    let sol = inverse(&g, &pose).unwrap();
    let c = link_clearance(&g, &sol);
    let slider = |i: usize| g.a0[i] + sol.lambda[i] * g.a[i];
    let mut rail = f64::INFINITY;
    let mut link = f64::INFINITY;
    for i in 0..6 {
        for j in 0..6 {
            if i == j {
                continue;
            }
            let d = segment_distance(&slider(i), &sol.b[i], &g.a0[j], &g.rail_end(j)).distance;
            rail = rail.min(d);
            if j > i {
                let d = segment_distance(&slider(i), &sol.b[i], &slider(j), &sol.b[j]).distance;
                link = link.min(d);
            }
        }
    }
    assert_eq!(c.link_rail.distance, rail);
    assert_eq!(c.link_link.distance, link);
    assert_ne!(c.link_rail.first, c.link_rail.second);
    assert!(c.link_link.first < c.link_link.second);
}

#[test]
fn fast_rails_form_matches_the_exact_link_clearance() {
    use hsm_model::collision::Rails;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(15);
    let mut designs = vec![
        problem("paper_initial.toml").design,
        problem("paper_optimum.toml").design,
    ];
    let b = hsm_model::design::Bounds::default();
    while designs.len() < 12 {
        let mut u = |[lo, hi]: [f64; 2]| lo + (hi - lo) * rng.random::<f64>();
        designs.push(hsm_model::Design::from_degrees(
            1000.0,
            800.0,
            u(b.h),
            u(b.beta),
            u(b.psi),
            u(b.l),
            u(b.r_b),
            u(b.alpha),
        ));
    }
    let mut compared = 0;
    for d in &designs {
        let g = Geometry::from_design(d);
        let Some(region) = Region::new(&g, &Default::default()) else {
            continue;
        };
        let f = |v: &Vec3| [v.x, v.y, v.z];
        let rails = Rails::new(
            &g.a0.each_ref().map(f),
            &g.a.each_ref().map(f),
            g.lambda_max,
        );
        for p in &region.poses {
            let Ok(sol) = inverse(&g, p) else { continue };
            let exact = link_clearance(&g, &sol);
            let fast = rails.link_clearance(&sol.lambda, &sol.b.each_ref().map(f));
            for (what, x, y) in [
                ("link-rail", exact.link_rail, fast.link_rail),
                ("link-link", exact.link_link, fast.link_link),
            ] {
                assert!(
                    (x.distance - y.distance).abs() <= 1e-9 * (1.0 + x.distance),
                    "{what}: exact {x:?} fast {y:?}"
                );
            }
            compared += 1;
        }
    }
    assert!(compared > 243 * 2, "{compared} poses compared");
}

/// The pair order of the fast link rule: every link against the five other rails and the
/// links after it, each pair once with its own skip bit, and a skip mask leaves out exactly
/// its pairs.
#[test]
fn link_pairs_are_each_measured_once_and_skipped_by_their_bit() {
    use hsm_model::collision::{Rails, LINK_PAIRS};
    let all: Vec<_> = Rails::pairs(0).collect();
    assert_eq!(all.len(), LINK_PAIRS);
    assert_eq!(LINK_PAIRS, 45);
    let mut bits: Vec<u32> = all.iter().map(|p| p.bit()).collect();
    bits.sort_unstable();
    bits.dedup();
    assert_eq!(bits.len(), LINK_PAIRS);
    assert!(bits.iter().all(|&b| b < 64));
    for p in &all {
        assert_ne!(p.first, p.second);
        assert!(p.rail || p.first < p.second, "{p:?}");
    }
    assert_eq!(all.iter().filter(|p| p.rail).count(), 30);
    let mut r = Xoshiro256PlusPlus::seed_from_u64(9);
    for _ in 0..100 {
        let skip: u64 = r.random();
        let kept: Vec<_> = Rails::pairs(skip).collect();
        let want: Vec<_> = all
            .iter()
            .copied()
            .filter(|p| skip & (1 << p.bit()) == 0)
            .collect();
        assert_eq!(kept, want);
    }
}

/// The rail gap skips the neighbouring rails whose boxes are farther apart than the smallest
/// gap so far; it gives exactly what measuring all six pairs gives (distance and rails), on
/// random designs across the bounds and on the paper's designs.
#[test]
fn actuator_spacing_equals_all_six_pairs_measured() {
    use hsm_jobs::bench::random_designs;
    use hsm_model::collision::Clearance;
    let b = problem("paper_initial.toml");
    let mut designs = random_designs(&b, 20_000, 3);
    designs.push(b.design);
    designs.push(problem("paper_optimum.toml").design);
    let mut farther = 0;
    for d in designs {
        let g = Geometry::from_design(&d);
        let mut want = Clearance {
            distance: f64::INFINITY,
            first: 0,
            second: 0,
        };
        let mut measured = Vec::new();
        for i in 0..6 {
            let j = (i + 1) % 6;
            let c = segment_distance(&g.a0[i], &g.rail_end(i), &g.a0[j], &g.rail_end(j));
            measured.push(c.distance);
            if c.distance < want.distance {
                want = Clearance {
                    distance: c.distance,
                    first: i,
                    second: j,
                };
            }
        }
        assert_eq!(actuator_spacing(&g), want, "{d:?}");
        farther += measured.iter().filter(|&&x| x > want.distance).count();
    }
    // The designs have pairs farther apart than their smallest gap: those the skip may skip.
    assert!(farther > 20_000, "{farther}");
}
