#!/usr/bin/env bash
# Submit a sharded full-grid sweep: the array of shards, then the merge once all succeeded.
# Usage: scripts/slurm/submit.sh [SHARDS]   (settings as in sweep-array.sbatch, via environment)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
shards=${1:-8}
array=$(sbatch --parsable --export=ALL --array="1-$shards" "$here/sweep-array.sbatch")
array=${array%%;*}
merge=$(sbatch --parsable --export=ALL --dependency="afterok:$array" "$here/sweep-merge.sbatch")
echo "array job $array ($shards shards), merge job $merge (after the array succeeds)"
