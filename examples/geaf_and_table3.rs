//! A design's GEAF and its Table 3: load a design file, assess it on the fast CPU engine, then
//! run the Monte Carlo of Table 2's error budget over its central region and print the 3 sigma
//! of every component beside the analytic value of the linear model.
//!
//! `cargo run --release --example geaf_and_table3 [DESIGN.toml]` (default: the paper optimum).

use hsm_gpu::{engine, Backend, Problem};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "data/paper_optimum.toml".into());
    let problem = Problem::load(path.as_ref())?;
    let engine = engine(Backend::Cpu)?;

    let a = &engine.assess(&problem, &[problem.design])?[0];
    match a.geaf_value() {
        Some(g) if a.feasible() => println!("{path}: GEAF {g:.5e}, every constraint holds"),
        Some(g) => println!("{path}: GEAF {g:.5e}, violates {:?}", a.violations),
        None => println!("{path}: no GEAF (violates {:?})", a.violations),
    }

    let trials = 20_000;
    let mc = engine.montecarlo(&problem, trials, 7, &|_| {})?;
    println!("Table 3 ({trials} trials, seed 7): 3 sigma, max over the region poses");
    let names = [
        "x um",
        "y um",
        "z um",
        "theta_x deg",
        "theta_y deg",
        "theta_z deg",
    ];
    for (k, name) in names.iter().enumerate() {
        println!(
            "  {name:<12} Monte Carlo {:>12.6}   analytic {:>12.6}",
            mc.three_sigma_mc[k], mc.three_sigma_analytic[k]
        );
    }
    Ok(())
}
