#!/usr/bin/env bash
# Real-GPU readiness check (issue 12): builds, runs the GPU-vs-CPU parity tests and a
# parity check of the binary's own --points, `bench --json`, `bench --tune` (the kernel
# tuning candidates, the fastest named), a 1 000 000-column kp diagram (1000 + 256
# periods) and a 1024 x 1024 Lyapunov map, and prints one summary table.
#
#   scripts/gpu-check.sh [--small] [--no-build] [--out DIR]
#
#   --small     the same steps at small sizes (seconds on the software adapter; run by the
#               test suite, tests/gpu_check.rs)
#   --no-build  use the binary in $MAGLEV_BIF (default target/release/maglev-bif) as it is
#               and skip the cargo parity tests (for a machine without a Rust toolchain)
#   --out DIR   where the figures, JSON and logs go (default: a new temporary folder)
#
# The adapter is wgpu's default or the one named by $MAGLEV_ADAPTER. Exits non-zero when a
# step fails; the table says which. Times are wall seconds of the whole command (start-up,
# kernels and writing every output file).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/.." && pwd)"
small=0
build=1
out=""
while [ $# -gt 0 ]; do
    case "$1" in
        --small) small=1 ;;
        --no-build) build=0 ;;
        --out) out="$2"; shift ;;
        -h|--help) sed -n '2,16p' "$0"; exit 0 ;;
        *) echo "gpu-check: unknown argument '$1' (see --help)" >&2; exit 2 ;;
    esac
    shift
done
out="${out:-$(mktemp -d "${TMPDIR:-/tmp}/gpu-check.XXXXXX")}"
mkdir -p "$out"
bin="${MAGLEV_BIF:-$root/target/release/maglev-bif}"
if [ -z "${XDG_RUNTIME_DIR:-}" ]; then
    XDG_RUNTIME_DIR="$(mktemp -d)"
    chmod 700 "$XDG_RUNTIME_DIR"
    export XDG_RUNTIME_DIR
fi

# Sizes: full, or small (the same protocol, shrunk).
if [ "$small" = 1 ]; then
    bench_args=(--size 256 --periods 17 --map-side 4 --map-periods 10 --no-single-thread)
    tune_args=(--size 256 --periods 17)
    diagram_set=(--set plot.x.steps=2000 --set plot.transient_periods=20
        --set plot.samples=16 --set plot.steps_per_period=100)
    map_set=(--set plot.x.steps=16 --set plot.y.steps=16 --set plot.transient_periods=20
        --set plot.periods=40 --set plot.steps_per_period=100 --set plot.max_period=8)
    parity_set=(--set plot.transient_periods=200 --set plot.samples=8)
else
    bench_args=(--size 65536 --periods 100 --no-single-thread --map-side 256)
    tune_args=(--size 65536 --periods 100)
    diagram_set=()
    map_set=()
    parity_set=()
fi
budget=(--budget 1e12)

rows=()
failed=0
# Records one table row: step, size, status, seconds, detail.
row() { rows+=("$(printf '%-14s | %-34s | %-4s | %8s | %s' "$1" "$2" "$3" "$4" "$5")"); }
now() { date +%s.%N; }
since() { awk -v a="$1" -v b="$(now)" 'BEGIN { printf "%.2f", b - a }'; }
# Runs "$@" with its output in $out/$log; returns its status.
logged() {
    local log="$1"
    shift
    "$@" >"$out/$log" 2>&1
}

# 1. Build.
if [ "$build" = 1 ]; then
    t=$(now)
    if logged build.log cargo build --release --manifest-path "$root/Cargo.toml"; then
        row build "cargo build --release" ok "$(since "$t")" "$bin"
    else
        row build "cargo build --release" FAIL "$(since "$t")" "see $out/build.log"
        failed=1
    fi
fi
if [ ! -x "$bin" ]; then
    echo "gpu-check: no binary at $bin (build it, or set MAGLEV_BIF)" >&2
    exit 1
fi
adapter="$("$bin" devices 2>/dev/null | head -1 || true)"
adapter="${adapter:-none}"

# 2. GPU-vs-CPU parity: the test suite's parity tests, then the binary's own --points.
if [ "$build" = 1 ]; then
    t=$(now)
    if logged parity-tests.log cargo test --release --manifest-path "$root/Cargo.toml" \
        --test integration -- gpu_parity points::; then
        passed="$(grep -o '[0-9]* passed' "$out/parity-tests.log" | tail -1)"
        row parity-tests "gpu_parity, points::" ok "$(since "$t")" "$passed"
    else
        row parity-tests "gpu_parity, points::" FAIL "$(since "$t")" "see $out/parity-tests.log"
        failed=1
    fi
fi
# Largest |difference| of u, du, v, dv between two points files with the same rows,
# relative to the largest |value| of the second (the states reach ~150 here, where f32
# itself rounds at ~1e-5).
max_diff() {
    paste -d, "$1" "$2" | awk -F, 'NR > 1 { for (k = 4; k <= 7; k++) {
        d = $k - $(k + 7); if (d < 0) d = -d; if (d > m) m = d
        a = $(k + 7); if (a < 0) a = -a; if (a > s) s = a } }
        END { printf "%.3g", (s > 0 ? m / s : m) + 0 }'
}
t=$(now)
parity_ok=1
for run in "cpu f64" "gpu f64" "gpu f32"; do
    set -- $run
    if ! logged "parity-$1-$2.log" "$bin" render --quiet --points --backend "$1" \
        --precision "$2" "$here/gpu-check/parity.toml" "${parity_set[@]}" \
        --out "$out/parity-$1-$2"; then
        parity_ok=0
    fi
done
if [ "$parity_ok" = 1 ]; then
    cpu="$out/parity-cpu-f64/parity.points.csv"
    d64="$(max_diff "$out/parity-gpu-f64/parity.points.csv" "$cpu")"
    d32="$(max_diff "$out/parity-gpu-f32/parity.points.csv" "$cpu")"
    if awk -v a="$d64" -v b="$d32" 'BEGIN { exit !(a <= 1e-10 && b <= 1e-3) }'; then
        row parity-points "kp 7640 (P2), 9000 (P1)" ok "$(since "$t")" \
            "max |gpu - cpu| / max |cpu|: f64 $d64 (<= 1e-10), f32 $d32 (<= 1e-3)"
    else
        row parity-points "kp 7640 (P2), 9000 (P1)" FAIL "$(since "$t")" \
            "max |gpu - cpu| / max |cpu|: f64 $d64 (> 1e-10?), f32 $d32 (> 1e-3?)"
        failed=1
    fi
else
    row parity-points "kp 7640 (P2), 9000 (P1)" FAIL "$(since "$t")" "see $out/parity-*.log"
    failed=1
fi

# 3. bench --json, the GPU in each precision (bench-f32.json, bench-f64.json).
for p in f32 f64; do
    t=$(now)
    json="$out/bench-$p.json"
    if "$bin" bench --json --precision "$p" "${bench_args[@]}" "${budget[@]}" >"$json" \
        2>"$out/bench-$p.log"; then
        # The first rate of `sweep.rates` is the GPU's, the second the CPU's (all threads).
        rates="$(grep '"instance_steps_per_s"' "$json" | head -2 |
            awk '{ gsub(",", "", $2); printf "%s%.3e", (NR > 1 ? " / " : ""), $2 }')"
        row "bench-$p" "${bench_args[*]:0:4}" ok "$(since "$t")" "steps/s gpu $p / cpu f64: $rates"
    else
        row "bench-$p" "${bench_args[*]:0:4}" FAIL "$(since "$t")" "see $out/bench-$p.log"
        failed=1
    fi
done

# 4. bench --tune in f32 (tune-f32.json): every candidate, the fastest and its gain.
t=$(now)
if "$bin" bench --tune --json --precision f32 "${tune_args[@]}" "${budget[@]}" \
    >"$out/tune-f32.json" 2>"$out/tune-f32.log"; then
    best="$(python3 -c 'import json, sys
j = json.load(open(sys.argv[1])); b = j["candidates"][j["best"]]; d = j["candidates"][0]
print("best: lanes %d, workgroup %d, steps/dispatch %s: %.3e steps/s, %.2fx the default" % (
    b["lanes_used"], b["workgroup_used"], b["steps_per_dispatch"] or "default",
    b["instance_steps_per_s"], b["instance_steps_per_s"] / d["instance_steps_per_s"]))' \
        "$out/tune-f32.json" 2>>"$out/tune-f32.log" || echo "see $out/tune-f32.json")"
    row tune-f32 "${tune_args[*]}" ok "$(since "$t")" "$best"
else
    row tune-f32 "${tune_args[*]}" FAIL "$(since "$t")" "see $out/tune-f32.log"
    failed=1
fi

# 5. The kp diagram and 6. the Lyapunov map.
# The detail of a scene's row: its work and wall rate (diagram) or its cell counts (map).
scene_detail() {
    local log="$1" seconds="$2" work
    work="$(grep -o '[0-9.e+]* instance-steps' "$log" | head -1 | cut -d' ' -f1)"
    if [ -n "$work" ]; then
        awk -v w="$work" -v s="$seconds" \
            'BEGIN { printf "%.3e instance-steps, %.3e per wall second", w, w / s }'
    else
        grep -o '[0-9]* cells: .*' "$log" | head -1 | cut -c1-100
    fi
}
scene_step() {
    local name="$1" scene="$2" size="$3"
    shift 3
    local t s
    t=$(now)
    if logged "$name.log" "$bin" render "$here/gpu-check/$scene" "$@" "${budget[@]}" \
        --out "$out/$name"; then
        s="$(since "$t")"
        row "$name" "$size" ok "$s" "$(scene_detail "$out/$name.log" "$s")"
    else
        row "$name" "$size" FAIL "$(since "$t")" "$(tail -1 "$out/$name.log" | cut -c1-110)"
        failed=1
    fi
}
if [ "$small" = 1 ]; then
    scene_step kp-diagram kp_diagram.toml "2000 columns x (20 + 16) periods" "${diagram_set[@]}"
    scene_step lyapunov-map lyapunov_map.toml "16 x 16 cells x (20 + 40) periods" "${map_set[@]}"
else
    scene_step kp-diagram kp_diagram.toml "1000000 columns x (1000 + 256) per."
    scene_step lyapunov-map lyapunov_map.toml "1024 x 1024 cells x (300 + 400) per."
fi

echo "gpu-check ($([ "$small" = 1 ] && echo small || echo full)) on: $adapter"
echo "outputs: $out"
printf '%-14s | %-34s | %-4s | %8s | %s\n' step size ok seconds detail
printf '%s\n' "${rows[@]}"
exit "$failed"
