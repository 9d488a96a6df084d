//! Design files: the shipped files load, and each kind of bad input is a clear error naming the
//! field and the reason.

use hsm_model::design::{Design, DesignFile, Problem};
use hsm_model::error::DesignError;

fn data(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("data")
        .join(name)
}

const GOOD: &str = "r_a = 1000.0\nlambda_max = 800.0\nh = 220.0\nbeta = 30.0\npsi = 83.6\nl = 992.8\nr_b = 165.0\nalpha = 0.0\n";

fn with(line_from: &str, line_to: &str) -> String {
    assert!(GOOD.contains(line_from));
    GOOD.replace(line_from, line_to)
}

fn err(text: &str) -> String {
    Problem::from_toml_str(text, "test.toml")
        .unwrap_err()
        .to_string()
}

#[test]
fn shipped_designs_load() {
    let a = Problem::load(&data("paper_initial.toml")).unwrap();
    assert_eq!(a.design, Design::paper_initial());
    let b = Problem::load(&data("paper_optimum.toml")).unwrap();
    assert_eq!(b.design, Design::paper_optimum());
    let text = format!(
        "{GOOD}\n{}",
        std::fs::read_to_string(data("error_budget.toml")).unwrap()
    );
    let c = Problem::from_toml_str(&text, "x").unwrap();
    assert_eq!(c.budget, Problem::new(Design::paper_initial()).budget);
}

#[test]
fn shipped_paper_designs_are_the_ones_in_paper_rs() {
    // The sample files hold the paper's designs exactly as `hsm_model::paper` writes them (file
    // units, no conversion in between).
    for (file, values) in [
        ("paper_initial.toml", hsm_model::paper::INITIAL),
        ("paper_optimum.toml", hsm_model::paper::OPTIMUM),
    ] {
        let text = std::fs::read_to_string(data(file)).unwrap();
        let f: DesignFile = toml::from_str(&text).unwrap();
        assert_eq!(f.design, values, "{file}");
        assert_eq!(f.region, None, "{file}");
        assert_eq!(f.budget, None, "{file}");
        assert_eq!(f.bounds, None, "{file}");
        assert_eq!(f.limits, None, "{file}");
    }
}

#[test]
fn round_trip_through_toml() {
    let mut p = Problem::new(Design::paper_optimum());
    p.region.half_z = 30.0;
    p.limits.joint_spacing = 80.0;
    let q = Problem::from_toml_str(&p.to_toml(), "x").unwrap();
    assert!((q.design.beta - p.design.beta).abs() < 1e-15);
    assert_eq!(q.region, p.region);
    assert_eq!(q.limits, p.limits);
}

#[test]
fn unknown_key() {
    let e = err(&format!("{GOOD}colour = 3\n"));
    assert!(
        e.contains("test.toml") && e.contains("unknown field `colour`"),
        "{e}"
    );
    let e = err(&format!("{GOOD}[region]\nhalf_w = 3\n"));
    assert!(e.contains("unknown field `half_w`"), "{e}");
}

#[test]
fn missing_field() {
    let e = err(&with("l = 992.8\n", ""));
    assert!(e.contains("missing field `l`"), "{e}");
}

#[test]
fn negative_or_non_finite_length() {
    let e = err(&with("r_b = 165.0", "r_b = -165.0"));
    assert!(e.contains("`r_b`") && e.contains("positive"), "{e}");
    let e = err(&with("l = 992.8", "l = nan"));
    assert!(e.contains("`l`") && e.contains("finite"), "{e}");
    let e = err(&with("h = 220.0", "h = inf"));
    assert!(e.contains("`h`") && e.contains("finite"), "{e}");
}

#[test]
fn r_a_too_small_for_h() {
    let e = err(&with("r_a = 1000.0", "r_a = 100.0"));
    assert!(e.contains("`r_a`") && e.contains("h/2"), "{e}");
}

#[test]
fn angles_out_of_range() {
    for (from, to, field) in [
        ("beta = 30.0", "beta = 95.0", "`beta`"),
        ("beta = 30.0", "beta = 0.0", "`beta`"),
        ("psi = 83.6", "psi = 130.0", "`psi`"),
        ("alpha = 0.0", "alpha = -90.0", "`alpha`"),
    ] {
        let e = err(&with(from, to));
        assert!(e.contains(field) && e.contains("degrees"), "{to}: {e}");
    }
}

#[test]
fn bad_tables() {
    let e = err(&format!("{GOOD}[region]\nlevels = 0\n"));
    assert!(e.contains("region.levels"), "{e}");
    let e = err(&format!("{GOOD}[budget]\nlink = -1\n"));
    assert!(e.contains("budget.link"), "{e}");
    let e = err(&format!("{GOOD}[bounds]\nh = [400, 150]\n"));
    assert!(e.contains("bounds.h") && e.contains("lo < hi"), "{e}");
}

#[test]
fn unreadable_file() {
    let e = Problem::load(std::path::Path::new("/nonexistent/d.toml")).unwrap_err();
    assert!(matches!(e, DesignError::Io { .. }));
    assert!(e.to_string().contains("/nonexistent/d.toml"));
}

#[test]
fn bounds_must_lie_in_each_variables_valid_range() {
    for (table, field, needle) in [
        ("beta = [0, 100]", "bounds.beta", "(0, 90]"),
        ("beta = [10, 90.5]", "bounds.beta", "(0, 90]"),
        ("psi = [20, 120]", "bounds.psi", "(0, 120)"),
        ("psi = [0, 110]", "bounds.psi", "(0, 120)"),
        ("alpha = [-90, 40]", "bounds.alpha", "(-90, 90)"),
        ("h = [150, 2000]", "bounds.h", "[0.000001, 2000)"),
        ("l = [0, 1400]", "bounds.l", "[0.000001, 1000000]"),
        ("r_b = [-5, 700]", "bounds.r_b", "[0.000001, 1000000]"),
    ] {
        let e = err(&format!("{GOOD}[bounds]\n{table}\n"));
        assert!(
            e.contains(field) && e.contains(needle) && e.contains("valid range"),
            "{table}: {e}"
        );
    }
    // Closed ends and interiors are accepted: beta may reach 90 degrees.
    let p = Problem::from_toml_str(
        &format!("{GOOD}[bounds]\nbeta = [1, 90]\npsi = [1, 119.9]\n"),
        "x",
    )
    .unwrap();
    assert_eq!(p.bounds.beta, [1.0, 90.0]);
}

#[test]
fn a_bound_is_exactly_two_numbers() {
    for table in ["h = [1, 2, 3]", "h = [150]", "h = []"] {
        let e = err(&format!("{GOOD}[bounds]\n{table}\n"));
        assert!(e.contains("exactly two numbers"), "{table}: {e}");
    }
}

#[test]
fn collision_limits_load_and_are_checked() {
    let p = Problem::from_toml_str(
        &format!("{GOOD}[limits]\nactuator_width = 80\nlink_clearance = 30\n"),
        "x",
    )
    .unwrap();
    assert_eq!(
        (p.limits.actuator_width, p.limits.link_clearance),
        (80.0, 30.0)
    );
    let d = Problem::new(Design::paper_initial());
    assert_eq!(
        (d.limits.actuator_width, d.limits.link_clearance),
        (100.0, 50.0)
    );
    let e = err(&format!("{GOOD}[limits]\nlink_clearance = -1\n"));
    assert!(e.contains("limits.link_clearance"), "{e}");
    let e = err(&format!("{GOOD}[limits]\nrail_width = 1\n"));
    assert!(e.contains("rail_width"), "{e}");
}

/// The default bounds follow the machine: a machine of r_a = 600 mm and lambda_max = 500 mm
/// gets h and r_b scaled by 0.6 and l by 1100 / 1800 (never r_b above r_a), the paper's machine
/// the defaults themselves; a partial `[bounds]` keeps the machine's defaults for the rest.
#[test]
fn default_bounds_scale_with_the_machine() {
    use hsm_model::design::Bounds;
    let paper = Problem::from_toml_str(GOOD, "paper.toml").unwrap();
    assert_eq!(paper.bounds, Bounds::default());
    let small = GOOD
        .replace("r_a = 1000.0", "r_a = 600.0")
        .replace("lambda_max = 800.0", "lambda_max = 500.0")
        .replace("l = 992.8", "l = 600.0")
        .replace("h = 220.0", "h = 130.0")
        .replace("r_b = 165.0", "r_b = 100.0");
    let p = Problem::from_toml_str(&small, "small.toml").unwrap();
    let close = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).abs() < 1e-9 && (a[1] - b[1]).abs() < 1e-9;
    assert!(close(p.bounds.h, [90.0, 240.0]), "{:?}", p.bounds.h);
    assert!(close(p.bounds.r_b, [60.0, 420.0]), "{:?}", p.bounds.r_b);
    let k = 1100.0 / 1800.0;
    assert!(
        close(p.bounds.l, [600.0 * k, 1400.0 * k]),
        "{:?}",
        p.bounds.l
    );
    assert!(p.bounds.r_b[1] <= p.design.r_a);
    assert_eq!(p.bounds.beta, Bounds::default().beta);
    // A partial table: l given, the others the machine's.
    let partial = format!("{small}[bounds]\nl = [500.0, 900.0]\n");
    let q = Problem::from_toml_str(&partial, "partial.toml").unwrap();
    assert_eq!(q.bounds.l, [500.0, 900.0]);
    assert_eq!(q.bounds.r_b, p.bounds.r_b);
    // The file of a problem names only bounds that differ from the machine's defaults, and
    // loads back to the same problem.
    for prob in [&p, &q] {
        let text = prob.to_toml();
        assert_eq!(text.contains("[bounds]"), prob.bounds != p.bounds, "{text}");
        let back = Problem::from_toml_str(&text, "back.toml").unwrap();
        assert_eq!(back.bounds, prob.bounds);
    }
}

/// A search's start design outside its own bounds is refused, naming the variable and the
/// bounds (an analysis of the one design, geaf, takes it).
#[test]
fn a_start_design_outside_its_bounds_is_refused() {
    let text = with("l = 992.8", "l = 700.0") + "[bounds]\nl = [800.0, 1400.0]\n";
    let p = Problem::from_toml_str(&text, "test.toml").unwrap();
    let e = p.design_within_bounds().unwrap_err().to_string();
    assert!(
        e.contains("field `l` = 700") && e.contains("outside its bounds [800, 1400]"),
        "{e}"
    );
}
