//! Command-line parsing and the commands of the README's tour.

/// `println!` that returns an error instead of panicking when stdout cannot take the line (a
/// reader that has exited, a full disk): the command stops with one line and exit code 1.
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        writeln!(std::io::stdout().lock(), $($arg)*).map_err($crate::cli::stdout_error)?;
    }};
}

/// `print!` as [`outln!`].
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        write!(std::io::stdout().lock(), $($arg)*).map_err($crate::cli::stdout_error)?;
    }};
}

mod bench;
mod calibrate;
mod eaf;
mod geaf;
mod init;
mod montecarlo;
mod optimise;
mod pareto;
mod progress;
mod reproduce;
mod sweep;
mod table_out;
mod tolerance;
mod workspace;

use anyhow::{Context, Result};
use clap::{Args, Parser, Subcommand, ValueEnum};
use hsm_engines::backend::{self, Backend, FallbackReport, Selection};
use hsm_engines::engine::Precision;
use hsm_jobs::sweep::SweepError;
use hsm_model::design::Problem;
use hsm_model::error::{DesignError, EngineError, TableError};
use std::path::Path;

/// Bad input the command line itself finds (a flag out of range, a missing option): exit
/// code 2, see [`exit_code`].
#[derive(Debug)]
pub struct BadInput(pub String);

impl std::fmt::Display for BadInput {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for BadInput {}

/// Wrap an error as bad input.
pub fn bad(e: impl std::fmt::Display) -> anyhow::Error {
    anyhow::Error::new(BadInput(e.to_string()))
}

/// The process exit code of an error, decided here only (docs/formats.md, Exit codes): 2 for bad input (the command
/// line's own [`BadInput`], a design file or table that cannot be used, a design the analysis
/// is not defined for, bad sweep parameters), 1 for every other failure.
/// Claim a command's output folder: `-` is refused (a folder is needed), the folder is created
/// and locked exclusively for the run (the sweep's lock: a second run writing the same folder
/// at once stops with exit 1 instead of mixing its files with the first's). The lock is held
/// until the returned value is dropped.
pub fn claim_out_folder(
    dir: &Path,
    command: &str,
    files: &str,
) -> Result<hsm_jobs::sweep::FolderLock> {
    if dir == Path::new("-") {
        return Err(bad(format!(
            "--out: {command} writes a folder ({files}), not -"
        )));
    }
    Ok(hsm_jobs::sweep::lock_folder(dir, None, command)?)
}

/// A failed write to stdout, as an error of the command (exit code 1).
pub fn stdout_error(e: std::io::Error) -> anyhow::Error {
    anyhow::anyhow!("cannot write to stdout: {e}")
}

pub fn exit_code(e: &anyhow::Error) -> u8 {
    let bad_input = e.is::<BadInput>()
        || e.is::<DesignError>()
        || e.is::<TableError>()
        || matches!(
            e.downcast_ref::<EngineError>(),
            Some(EngineError::Analysis(_))
        )
        || matches!(e.downcast_ref::<SweepError>(), Some(SweepError::Input(_)));
    if bad_input {
        2
    } else {
        1
    }
}

#[derive(Parser)]
#[command(
    name = "hsm-gpu",
    version,
    about = "Accuracy analysis and optimal design of HexaSlide (6-PUS) parallel manipulators"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Write a commented design file with every table at its default (never overwrites).
    Init(init::InitArgs),
    /// EAF at one pose, or at every pose of a CSV table (mm; R = Rx(theta) Ry(psi) Rz(phi), degrees).
    Eaf(eaf::EafArgs),
    /// GEAF and constraints of one design, or of every design of a CSV table.
    Geaf(geaf::GeafArgs),
    /// Monte Carlo error propagation beside the exact covariance.
    Montecarlo(montecarlo::McArgs),
    /// Minimise GEAF subject to the constraints, from a start design.
    #[command(alias = "optimize")]
    Optimise(optimise::OptimiseArgs),
    /// The paper's tables beside this engine's numbers.
    Reproduce(reproduce::ReproduceArgs),
    /// Throughput of every available engine on one fixed workload.
    Bench(bench::BenchArgs),
    /// Design-space maps of GEAF over pairs of variables (--grid), or the full N^6 grid (--full);
    /// one of the two is required.
    Sweep(sweep::SweepArgs),
    /// Combine the shards of a `sweep --full --shard I/N` into the result of one run.
    Merge(sweep::MergeArgs),
    /// The constant-orientation workspace: volume, z range, sections (paper Fig. 6).
    Workspace(workspace::WorkspaceArgs),
    /// Error-source contributions and the cost-optimal tolerances for an accuracy target.
    Tolerance(tolerance::ToleranceArgs),
    /// The front of GEAF against the collision-free workspace volume (the accuracy-room
    /// trade-off), checked by the reference engine.
    Pareto(pareto::ParetoArgs),
    /// Calibration pose planning: what N measured poses identify and the accuracy after
    /// calibration.
    Calibrate(calibrate::CalibrateArgs),
}

#[derive(Clone, Copy, ValueEnum, Debug, PartialEq, Eq)]
pub enum BackendArg {
    Auto,
    Gpu,
    Cpu,
    Reference,
}

#[derive(Clone, Copy, ValueEnum, Debug, PartialEq, Eq)]
pub enum PrecisionArg {
    F32,
    F64,
}

/// Options of every computing command.
#[derive(Args, Clone, Debug)]
pub struct EngineArgs {
    /// Engine: auto takes a hardware GPU, else the fast CPU path.
    #[arg(long, value_enum, default_value = "auto")]
    pub backend: BackendArg,
    /// Arithmetic of the GPU shaders (the CPU engines are always f64).
    #[arg(long, value_enum, default_value = "f32")]
    pub precision: PrecisionArg,
}

impl EngineArgs {
    /// Choose the engine. Stderr hears of it only when `auto` fell back to the CPU (one short
    /// note); `--json` names the engine in its `engine` object.
    pub fn select(&self) -> Result<Selection> {
        let backend = match self.backend {
            BackendArg::Auto => Backend::Auto,
            BackendArg::Gpu => Backend::Gpu,
            BackendArg::Cpu => Backend::Cpu,
            BackendArg::Reference => Backend::Reference,
        };
        let precision = match self.precision {
            PrecisionArg::F32 => Precision::F32,
            PrecisionArg::F64 => Precision::F64,
        };
        let s = backend::select(backend, precision, warn_on_fallback())?;
        if let Some(why) = &s.fallback {
            eprintln!("note: {why}");
        }
        Ok(s)
    }
}

/// The fallback report of the command line: one warning on stderr.
pub fn warn_on_fallback() -> FallbackReport {
    Box::new(|event| eprintln!("warning: {event}"))
}

pub use hsm_jobs::report::{engine_json, num};

/// Load a design file (its [`DesignError`] is bad input).
pub fn load_problem(path: &Path) -> Result<Problem> {
    Ok(Problem::load(path)?)
}

/// Print one JSON object on stdout.
pub fn print_json(v: &serde_json::Value) -> Result<()> {
    outln!("{}", serde_json::to_string_pretty(v)?);
    Ok(())
}

/// On SIGINT or SIGTERM (one path for both): remove this process's temporary files (no half-written `.NAME.tmpPID` stays
/// behind) and exit with 128 + the signal (130, 143). Complete outputs, checkpoints and locks are left as
/// they are (the lock goes with the process); `--resume` continues.
fn on_interrupt() {
    #[cfg(unix)]
    install_interrupt_handler();
}

#[cfg(unix)]
fn install_interrupt_handler() {
    // The handler thread of signal-hook: the signal only wakes it, the cleanup runs here.
    use signal_hook::consts::{SIGINT, SIGTERM};
    let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM]) else {
        return;
    };
    std::thread::spawn(move || {
        if let Some(signal) = signals.forever().next() {
            let removed = hsm_model::io::remove_temporaries();
            let name = if signal == SIGTERM {
                "terminated"
            } else {
                "interrupted"
            };
            eprintln!("{name}: {removed} temporary file(s) removed");
            // 128 + the signal, as a shell reports a process the signal ended.
            std::process::exit(128 + signal);
        }
    });
}

/// Parse the command line and run the command.
pub fn main() -> Result<()> {
    on_interrupt();
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            if matches!(
                e.kind(),
                clap::error::ErrorKind::DisplayHelp | clap::error::ErrorKind::DisplayVersion
            ) {
                e.print()?;
                return Ok(());
            }
            // clap's message starts with its own "error: ", and main adds one.
            let text = e.render().to_string();
            let text = text.trim_end();
            return Err(bad(text.strip_prefix("error: ").unwrap_or(text)));
        }
    };
    match cli.command {
        Command::Init(a) => init::run(&a),
        Command::Eaf(a) => eaf::run(&a),
        Command::Geaf(a) => geaf::run(&a),
        Command::Montecarlo(a) => montecarlo::run(&a),
        Command::Optimise(a) => optimise::run(&a),
        Command::Reproduce(a) => reproduce::run(&a),
        Command::Bench(a) => bench::run(&a),
        Command::Sweep(a) => sweep::run_sweep(&a),
        Command::Merge(a) => sweep::run_merge(&a),
        Command::Workspace(a) => workspace::run(&a),
        Command::Tolerance(a) => tolerance::run(&a),
        Command::Pareto(a) => pareto::run(&a),
        Command::Calibrate(a) => calibrate::run(&a),
    }
}

/// Write a CSV table atomically (a temporary file renamed into place), or to stdout for "-".
pub fn write_csv(path: &Path, header: &[String], rows: &[Vec<String>]) -> Result<()> {
    let mut buf = Vec::new();
    {
        let mut w = csv::Writer::from_writer(&mut buf);
        w.write_record(header)?;
        for r in rows {
            w.write_record(r)?;
        }
        w.flush()?;
    }
    if path == Path::new("-") {
        use std::io::Write;
        std::io::stdout().write_all(&buf)?;
        return Ok(());
    }
    hsm_model::io::write_atomic(path, &buf)?;
    Ok(())
}

/// Plot best GEAF against evaluations.
pub fn plot_convergence(path: &Path, log: &[hsm_jobs::optimise::LogRow]) -> Result<()> {
    let points: Vec<(f64, f64)> = log
        .iter()
        .map(|r| (r.evaluations as f64, r.best_geaf))
        .collect();
    // An IPOP restart begins where the run number changes: mark it at the evaluations done
    // before its first generation.
    let restarts: Vec<f64> = log
        .windows(2)
        .filter(|w| w[1].run != w[0].run)
        .map(|w| w[0].evaluations as f64)
        .collect();
    hsm_plot::convergence_restarts_png(path, &points, &restarts, "optimise: best feasible GEAF")
        .with_context(|| format!("writing {}", path.display()))
}

/// Draw the designs side by side (top and side views).
pub fn plot_designs(path: &Path, designs: &[(&str, hsm_model::design::Design)]) -> Result<()> {
    hsm_plot::designs_png(path, designs).with_context(|| format!("writing {}", path.display()))
}
