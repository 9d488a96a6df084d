//! An optimisation with your own bounds and limits: start from the paper's initial design,
//! narrow the bounds of the link length and the base radius, tighten the joint spacing, and
//! minimise GEAF with CMA-ES on the fast CPU engine (polished on the f64 reference).
//!
//! `cargo run --release --example optimise_own_bounds`

use hsm_gpu::{engine, optimise, Backend, OptimiseOptions, Problem};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut problem = Problem::load("data/paper_initial.toml".as_ref())?;
    problem.bounds.l = [900.0, 1200.0];
    problem.bounds.r_b = [250.0, 550.0];
    problem.limits.joint_spacing = 60.0;
    problem.validate()?;

    let fast = engine(Backend::Cpu)?;
    let reference = engine(Backend::Reference)?;
    let opts = OptimiseOptions {
        seed: 3,
        max_evals: 3_000,
        ..OptimiseOptions::default()
    };
    let r = optimise(&problem, fast.as_ref(), reference.as_ref(), &opts, |_| {})?;
    let d = r.best.design;
    println!(
        "best GEAF {:.5e} ({}feasible) after {} evaluations ({:.2} s): {}",
        r.geaf,
        if r.feasible { "" } else { "not " },
        r.evaluations,
        r.seconds,
        r.stop
    );
    println!(
        "h {:.2} mm, beta {:.2} deg, psi {:.2} deg, l {:.2} mm, r_b {:.2} mm, alpha {:.2} deg",
        d.h,
        d.beta.to_degrees(),
        d.psi.to_degrees(),
        d.l,
        d.r_b,
        d.alpha.to_degrees()
    );
    for m in r.margins.iter().filter(|m| m.active) {
        println!(
            "active: {} (margin {:.3} {})",
            m.constraint, m.margin, m.unit
        );
    }
    assert!(d.l >= 900.0 && d.l <= 1200.0 && d.r_b >= 250.0 && d.r_b <= 550.0);
    Ok(())
}
