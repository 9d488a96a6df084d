//! The Slurm job-array scripts of `scripts/slurm/`, run locally: each array task's command with
//! the array variables set by hand, then the merge job; the merged result must equal one
//! unsharded run byte for byte, and a requeued task must finish at once without changing it.

use std::path::{Path, PathBuf};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_hsm-gpu");

fn script(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scripts/slurm")
        .join(name)
}

/// Run a job script as Slurm would run it on a node: bash, with the job's environment.
fn run_job(name: &str, out: &Path, task: Option<(usize, usize)>) {
    let mut c = Command::new("bash");
    c.arg(script(name))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env("HSM_GPU", BIN)
        .env("DESIGN", "data/paper_optimum.toml")
        .env("LEVELS", "3")
        .env("TOP", "7")
        .env("CHUNK", "64")
        .env("BACKEND", "cpu")
        .env("OUT", out);
    if let Some((id, count)) = task {
        c.env("SLURM_ARRAY_TASK_ID", id.to_string())
            .env("SLURM_ARRAY_TASK_COUNT", count.to_string());
    }
    let o = c.output().unwrap();
    assert!(
        o.status.success(),
        "{name} task {task:?} failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn array_tasks_and_merge_equal_one_run() {
    let out = tempfile::tempdir().unwrap();
    let one = tempfile::tempdir().unwrap();
    let shards = 3;
    for id in 1..=shards {
        run_job("sweep-array.sbatch", out.path(), Some((id, shards)));
    }
    run_job("sweep-merge.sbatch", out.path(), None);
    let single = Command::new(BIN)
        .args(["sweep", "--full", "3", "--top", "7", "--chunk", "64"])
        .args([
            "--backend",
            "cpu",
            "--design",
            "data/paper_optimum.toml",
            "--out",
        ])
        .arg(one.path())
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(single.status.success());
    let merged = out.path().join("merged");
    for f in ["full.json", "full-top.csv", "full-marginals.csv"] {
        let (a, b) = (
            std::fs::read(one.path().join(f)).unwrap(),
            std::fs::read(merged.join(f)).unwrap(),
        );
        assert!(a == b, "{f}: merged shards differ from one run");
    }
    // A requeued task finds its shard complete and leaves it as it is.
    let shard = out.path().join("shard-2/full-shard-2-of-3.json");
    let before = std::fs::read(&shard).unwrap();
    run_job("sweep-array.sbatch", out.path(), Some((2, shards)));
    assert_eq!(std::fs::read(&shard).unwrap(), before);
}

#[test]
fn a_task_outside_an_array_is_refused() {
    let out = tempfile::tempdir().unwrap();
    let o = Command::new("bash")
        .arg(script("sweep-array.sbatch"))
        .env_remove("SLURM_ARRAY_TASK_ID")
        .env("HSM_GPU", BIN)
        .env("OUT", out.path())
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("SLURM_ARRAY_TASK_ID"));
}

#[test]
fn the_scripts_ask_for_resources_and_chain_the_merge() {
    let array = std::fs::read_to_string(script("sweep-array.sbatch")).unwrap();
    for line in [
        "#SBATCH --array=",
        "#SBATCH --cpus-per-task=",
        "#SBATCH --mem=",
        "#SBATCH --time=",
    ] {
        assert!(array.contains(line), "sweep-array.sbatch lacks {line}");
    }
    let submit = std::fs::read_to_string(script("submit.sh")).unwrap();
    assert!(submit.contains("--dependency=\"afterok:$array\""));
}
