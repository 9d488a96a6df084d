#!/usr/bin/env bash
# One shard of a full-grid design sweep per Slurm array task; sweep-merge.sbatch combines them.
# Submit both with ./submit.sh (it chains the merge after the array with --dependency=afterok).
#
#SBATCH --job-name=hsm-sweep
#SBATCH --array=1-8
#SBATCH --cpus-per-task=8
#SBATCH --mem=2G
#SBATCH --time=04:00:00
#SBATCH --requeue
#SBATCH --output=hsm-sweep-%A_%a.log
# With GPU nodes, ask for one GPU per task (and leave BACKEND=auto):
##SBATCH --gres=gpu:1
#
# Settings (environment, with defaults): HSM_GPU (the binary), DESIGN (base design file),
# LEVELS (N: the grid has N^6 designs), TOP (best designs kept), CHUNK (designs per chunk: all
# shards of one sweep must use the same), BACKEND (auto|gpu|cpu), OUT (output folder; task I
# writes OUT/shard-I).
#
# Each task runs with --resume: a requeued or preempted task continues from its checkpoint, and
# a task whose shard is already complete returns at once. Outside Slurm, set
# SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT by hand to run one task (tests/slurm.rs does).
set -euo pipefail
HSM_GPU=${HSM_GPU:-hsm-gpu}
DESIGN=${DESIGN:-data/paper_optimum.toml}
LEVELS=${LEVELS:-24}
TOP=${TOP:-20}
CHUNK=${CHUNK:-16384}
BACKEND=${BACKEND:-auto}
OUT=${OUT:-sweep-full}
: "${SLURM_ARRAY_TASK_ID:?not an array task: set SLURM_ARRAY_TASK_ID (1..N)}"
: "${SLURM_ARRAY_TASK_COUNT:?not an array task: set SLURM_ARRAY_TASK_COUNT (N)}"

exec "$HSM_GPU" sweep --full "$LEVELS" --top "$TOP" --chunk "$CHUNK" --backend "$BACKEND" \
    --design "$DESIGN" --shard "$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT" \
    --out "$OUT/shard-$SLURM_ARRAY_TASK_ID" --resume
