#!/usr/bin/env bash
# Combines the shards written by sweep-array.sbatch into OUT/merged (full.json, full-top.csv,
# full-marginals.csv), identical to one unsharded run. Submitted by ./submit.sh to start only
# after every array task succeeded; merge refuses (exit 2) a missing or incomplete shard.
#
#SBATCH --job-name=hsm-merge
#SBATCH --cpus-per-task=1
#SBATCH --mem=1G
#SBATCH --time=00:10:00
#SBATCH --output=hsm-merge-%j.log
set -euo pipefail
HSM_GPU=${HSM_GPU:-hsm-gpu}
OUT=${OUT:-sweep-full}

exec "$HSM_GPU" merge "$OUT"/shard-* --out "$OUT/merged"
