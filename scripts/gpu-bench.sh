#!/usr/bin/env bash
# Throughput of the engines on a real GPU: builds release and runs
#   hsm-gpu bench --json --backend gpu
# Prints the bench JSON on stdout (diagnostics on stderr) and, with --tests, also runs the GPU
# test suite with HSM_GPU_REQUIRE=1 (a missing adapter fails).
#
# Usage: scripts/gpu-bench.sh [--tests] [--allow-software] [extra bench arguments...]
#   --allow-software   accept a software adapter (lavapipe); by default the script fails unless
#                      the adapter the bench used is a hardware GPU.
# Env: CARGO_OFFLINE=1 builds with --offline (machines without network: vendor or pre-fetch
#      the crates first, e.g. `cargo fetch` on a connected machine with the same Cargo.lock).
#      OUT=DIR also writes DIR/gpu-bench.json and DIR/gpu-bench.log.
set -euo pipefail
cd "$(dirname "$0")/.."

run_tests=0
allow_software=0
bench_args=()
for a in "$@"; do
    case "$a" in
        --tests) run_tests=1 ;;
        --allow-software) allow_software=1 ;;
        *) bench_args+=("$a") ;;
    esac
done

offline=()
if [[ "${CARGO_OFFLINE:-0}" == 1 ]]; then offline=(--offline); fi

log() { echo "gpu-bench: $*" >&2; }

if command -v nvidia-smi >/dev/null 2>&1; then
    nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader >&2 || true
else
    log "nvidia-smi not found (no NVIDIA driver on this machine?)"
fi

log "building release"
cargo build --release "${offline[@]}" >&2

out_dir="${OUT:-}"
json="$(mktemp)"
trap 'rm -f "$json"' EXIT
log "running: hsm-gpu bench --json --backend gpu ${bench_args[*]:-}"
./target/release/hsm-gpu bench --json --backend gpu "${bench_args[@]}" >"$json"
cat "$json"
if [[ -n "$out_dir" ]]; then
    mkdir -p "$out_dir"
    cp "$json" "$out_dir/gpu-bench.json"
fi

# The bench must have run on a hardware GPU (lavapipe/llvmpipe/SwiftShader are software).
if [[ "$allow_software" == 0 ]] && grep -qiE 'llvmpipe|lavapipe|swiftshader|"Cpu"|, Cpu' "$json"; then
    log "the GPU engine ran on a software adapter; pass --allow-software to accept that"
    exit 1
fi

if [[ "$run_tests" == 1 ]]; then
    log "running the GPU test suite (HSM_GPU_REQUIRE=1)"
    HSM_GPU_REQUIRE=1 cargo test --release "${offline[@]}" --test gpu --test gpu_shaders 2>&1 |
        tee ${out_dir:+"$out_dir/gpu-bench.log"} >&2
fi
