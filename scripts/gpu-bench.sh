#!/usr/bin/env bash
# One short, self-contained check of the GPU engines on a real GPU machine (no Rust toolchain
# needed there): runs a prebuilt binary, checks that the Vulkan loader and an NVIDIA adapter are
# present, checks the GPU engines against the fast CPU engine on the same designs (relative GEAF
# error, verdict mismatches) and each Monte Carlo against the analytic 3 sigma, then times a
# large workload (warm-up, median of 5) and prints kernel (timestamp) and end-to-end EAF/s,
# trial-poses/s and the host share; then a full N^6 grid reduced on the device (`sweep --full`),
# checked against the fast CPU engine at a small N (feasible count, designs per violated
# constraint, the best GEAF) and timed at a large N. Exits nonzero on any failure.
#
# Build the binary on a development machine and strip it (the release profile keeps line
# tables: ~75 MB; stripped ~11 MB, under the 64 MiB the script accepts):
#   cargo build --release && strip -o hsm-gpu target/release/hsm-gpu
# then copy that file and this script (HSM_GPU_BIN=./hsm-gpu, or as target/release/hsm-gpu).
#
# Usage: scripts/gpu-bench.sh [--quick] [--allow-software]
#   --quick            small sizes (checking the script itself, e.g. on lavapipe)
#   --allow-software   accept a software adapter (lavapipe/llvmpipe); also HSM_GPU_ALLOW_SOFTWARE=1
# Env: HSM_GPU_BIN=PATH (default target/release/hsm-gpu), OUT=DIR (also writes the JSON there),
#      DESIGNS, MC_TRIALS, CHECK_DESIGNS, CHECK_MC_TRIALS, FULL_CHECK_N, FULL_N override the sizes.
set -euo pipefail
cd "$(dirname "$0")/.."

quick=0
allow_software="${HSM_GPU_ALLOW_SOFTWARE:-0}"
for a in "$@"; do
    case "$a" in
        --quick) quick=1 ;;
        --allow-software) allow_software=1 ;;
        *) echo "gpu-bench: unknown argument $a" >&2; exit 2 ;;
    esac
done

log() { echo "gpu-bench: $*" >&2; }
fail() { log "FAIL: $*"; exit 1; }

bin="${HSM_GPU_BIN:-target/release/hsm-gpu}"
[[ -x "$bin" ]] || fail "no executable $bin (build it as the header of this script says)"
size=$(stat -c %s "$bin")
(( size < 64 * 1024 * 1024 )) || fail "$bin is $size bytes (over 64 MiB: build it stripped)"

if [[ "$quick" == 1 ]]; then
    designs="${DESIGNS:-200}" mc_trials="${MC_TRIALS:-2000}"
    check_designs="${CHECK_DESIGNS:-100}" check_mc="${CHECK_MC_TRIALS:-2000}" repeats=2
    full_check_n="${FULL_CHECK_N:-3}" full_n="${FULL_N:-3}"
else
    designs="${DESIGNS:-1000000}" mc_trials="${MC_TRIALS:-10000000}"
    check_designs="${CHECK_DESIGNS:-5000}" check_mc="${CHECK_MC_TRIALS:-100000}" repeats=5
    full_check_n="${FULL_CHECK_N:-5}" full_n="${FULL_N:-10}"
fi

log "nvidia-smi:"
if command -v nvidia-smi >/dev/null 2>&1; then
    nvidia-smi >&2 || log "nvidia-smi failed"
else
    log "nvidia-smi not found"
fi

# The Vulkan loader and the adapters wgpu sees (the binary lists them in bench's device line
# and the notes; vulkaninfo, where installed, gives the loader's own view).
if command -v vulkaninfo >/dev/null 2>&1; then
    vulkaninfo --summary 2>/dev/null | grep -E "deviceName|driverName|apiVersion" >&2 || true
fi
ldconfig -p 2>/dev/null | grep -q libvulkan.so || [[ -e /usr/lib/x86_64-linux-gnu/libvulkan.so.1 ]] ||
    fail "no Vulkan loader (libvulkan.so.1)"

out_dir="${OUT:-}"
[[ -n "$out_dir" ]] && mkdir -p "$out_dir"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# 1. Correctness: GPU vs fast CPU on the same designs, Monte Carlo vs analytic (bench --check
#    exits 1 on a failed check, or when no GPU engine ran).
log "check: $check_designs designs, $check_mc Monte Carlo trials"
"$bin" bench --backend gpu --check --json --designs "$check_designs" --reference-designs 1 \
    --mc-trials "$check_mc" --repeats 1 >"$tmp/check.json" || {
    cat "$tmp/check.json" >&2 2>/dev/null || true
    fail "bench --check failed"
}

# The adapter the GPU engines ran on.
devices=$(grep -E '"device": ' "$tmp/check.json" | grep -vi '"device": "CPU' || true)
log "GPU engines ran on:"
echo "$devices" >&2
if ! echo "$devices" | grep -qi nvidia; then
    if [[ "$allow_software" == 1 ]] && echo "$devices" | grep -qiE 'llvmpipe|lavapipe|swiftshader|Cpu'; then
        log "no NVIDIA adapter: accepting the software adapter (--allow-software)"
    else
        fail "the GPU engines did not run on an NVIDIA adapter (--allow-software accepts lavapipe)"
    fi
fi
grep -A8 '"agreement"' "$tmp/check.json" >&2 || true

# 2. Throughput: a large workload, warm-up, median of the repeats.
log "timing: $designs designs, $mc_trials trials, median of $repeats"
"$bin" bench --backend gpu --json --designs "$designs" --reference-designs 1 \
    --mc-trials "$mc_trials" --repeats "$repeats" >"$tmp/bench.json" || fail "bench failed"
[[ -n "$out_dir" ]] && cp "$tmp/check.json" "$tmp/bench.json" "$out_dir/"

# A summary per engine (bench's JSON keys are sorted: speedup_vs_reference closes an engine).
awk '
    function val() { v = $2; gsub(/[",]/, "", v); return v }
    /"name":/ { name = val() }
    /"precision":/ { prec = val() }
    /"median_eaf_per_second":/ { e2e = val() }
    /"kernel_eaf_per_second":/ { kern = val() }
    /"host_share":/ { host = val() }
    /"mc_trial_poses_per_second":/ { mc = val() }
    /"mc_kernel_trial_poses_per_second":/ { mck = val() }
    /"mc_vs_analytic":/ { mcva = val() }
    /"speedup_vs_reference":/ {
        printf "%-10s %-4s end-to-end %s EAF/s, kernel %s EAF/s, host share %s; MC %s trial-poses/s (kernel %s), MC vs analytic %s\n",
            name, prec, e2e, kern, host, mc, mck, mcva
    }
' "$tmp/bench.json"
# 3. A full grid reduced on the device: against the fast CPU at full_check_n (the verdicts are
#    the host's, so the counts must be equal; the best GEAF within f32's 1e-3), then timed at
#    full_n.
full() { # backend n dir
    "$bin" sweep --full "$2" --design data/paper_optimum.toml --out "$3" --backend "$1" \
        --json --force 2>/dev/null
}
counts() { # full.json: the feasible count and the violations block
    grep -E '"(evaluated|feasible)":' "$1"
    sed -n '/"violations": {/,/}/p' "$1"
}
first_geaf() { grep -m1 '"geaf":' "$1" | tr -d ' ",' | cut -d: -f2; }
log "full grid: ${full_check_n}^6 designs on the GPU against the fast CPU"
full gpu "$full_check_n" "$tmp/full-gpu" >"$tmp/full-gpu.json" || fail "sweep --full (gpu) failed"
full cpu "$full_check_n" "$tmp/full-cpu" >"$tmp/full-cpu.json" || fail "sweep --full (cpu) failed"
diff <(counts "$tmp/full-gpu/full.json") <(counts "$tmp/full-cpu/full.json") >&2 ||
    fail "the full grid's counts differ between the GPU and the fast CPU"
g=$(first_geaf "$tmp/full-gpu/full.json") c=$(first_geaf "$tmp/full-cpu/full.json")
awk -v g="$g" -v c="$c" 'BEGIN { d = (g - c) / c; if (d < 0) d = -d;
    printf "best GEAF gpu %s cpu %s, relative difference %.2e\n", g, c, d; exit !(d <= 1e-3) }' ||
    fail "the full grid's best GEAF differs by more than 1e-3"
log "full grid: timing ${full_n}^6 designs on the GPU (reduced on the device)"
full gpu "$full_n" "$tmp/full-time" >"$tmp/full-time.json" || fail "sweep --full (gpu) failed"
[[ -n "$out_dir" ]] && cp "$tmp/full-time.json" "$out_dir/"
awk '
    function val() { v = $2; gsub(/[",]/, "", v); return v }
    /"designs":/ { n = val() }
    /"eaf_per_second":/ { e = val() }
    /"seconds":/ { t = val() }
    END { printf "full grid: %s designs in %s s, %s EAF/s end to end\n", n, t, e }
' "$tmp/full-time.json"
log "OK"
