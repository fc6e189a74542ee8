#!/usr/bin/env bash
# GPU check for a machine with a GPU (or, with small sizes, Mesa lavapipe): builds, runs
# the GPU-vs-CPU accuracy tests (tests/suite/gpu.rs, sweeps/paper.toml included; they print the
# measured worst deviation of every column beside its documented tolerance), then `elevib bench --backend gpu
# --gpu-only` for each kernel at each size, and writes ONE JSON file with the adapter,
# the figures and the tolerances. Meant to finish in under 8 minutes: a run that would
# start after GPU_CHECK_BUDGET_S is skipped (and listed as skipped), each run has its own
# timeout.
#
# Usage: scripts/gpu-check.sh            (hardware sizes 1e4 1e5 1e6)
#        GPU_CHECK_SIZES="200 1000" GPU_CHECK_DURATION=0.5 scripts/gpu-check.sh   (lavapipe)
#
# Environment (all optional):
#   GPU_CHECK_SIZES     variants per bench run (default "10000 100000 1000000")
#   GPU_CHECK_KERNELS   kernels (default "lanes group")
#   GPU_CHECK_DURATION  simulated seconds per variant (default 2)
#   GPU_CHECK_REPEATS   timed repetitions per run, median reported (default 1)
#   GPU_CHECK_RUN_TIMEOUT_S  timeout of one bench run (default 120)
#   GPU_CHECK_BUDGET_S  no bench run starts after this many seconds (default 420)
#   GPU_CHECK_SKIP_BUILD=1   use the binary already built (no cargo build)
#   GPU_CHECK_BIN       the elevib binary (default target/release/elevib)
#
# The build and the tests need cargo with the crates at hand (network, or a vendored /
# cached registry). On a machine that has neither, carry a stripped release binary and run
# GPU_CHECK_SKIP_BUILD=1 GPU_CHECK_SKIP_TESTS=1 GPU_CHECK_BIN=path/elevib (figures only;
# the accuracy tests then need a build).
#   GPU_CHECK_SKIP_TESTS=1   skip the accuracy tests (figures only)
#   GPU_CHECK_OUT       output folder (default $OUT if set, else target/gpu-check)
set -u
cd "$(dirname "$0")/.."
start=$(date +%s)
elapsed() { echo $(($(date +%s) - start)); }

sizes=${GPU_CHECK_SIZES:-"10000 100000 1000000"}
kernels=${GPU_CHECK_KERNELS:-"lanes group"}
duration=${GPU_CHECK_DURATION:-2}
repeats=${GPU_CHECK_REPEATS:-1}
run_timeout=${GPU_CHECK_RUN_TIMEOUT_S:-120}
budget=${GPU_CHECK_BUDGET_S:-420}
out=${GPU_CHECK_OUT:-${OUT:-target/gpu-check}}
mkdir -p "$out"
json="$out/gpu-check.json"
log="$out/gpu-check.log"
: >"$log"
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-$(mktemp -d)}

# A JSON string from arbitrary text (quotes, backslashes, control characters escaped).
jstr() {
    printf '%s' "$1" | sed -e 's/\\/\\\\/g' -e 's/"/\\"/g' | tr '\n\t\r' '   ' | sed -e 's/^/"/' -e 's/$/"/'
}

build_ok=true
if [ "${GPU_CHECK_SKIP_BUILD:-0}" != 1 ]; then
    echo "[gpu-check $(elapsed)s] cargo build --release" >&2
    if ! cargo build --release >>"$log" 2>&1; then
        build_ok=false
    fi
fi
bin=${GPU_CHECK_BIN:-target/release/elevib}
[ -x "$bin" ] || build_ok=false

tests_status=skipped
parity=null
if $build_ok && [ "${GPU_CHECK_SKIP_TESTS:-0}" != 1 ]; then
    echo "[gpu-check $(elapsed)s] cargo test --release --test suite gpu::" >&2
    tlog="$out/gpu-tests.log"
    # --include-ignored: the parity of the main job, sweeps/paper.toml, too.
    if cargo test --release --test suite -- --include-ignored --nocapture --test-threads 1 gpu:: >"$tlog" 2>&1; then
        tests_status=passed
    else
        tests_status=failed
    fi
    lines=$(grep '^gpu-parity: ' "$tlog" | sed 's/^gpu-parity: //' | paste -sd, -)
    [ -n "$lines" ] && parity="[$lines]"
fi

runs=""
add_run() {
    [ -n "$runs" ] && runs="$runs,"
    runs="$runs$1"
}
adapter=""
if $build_ok; then
    for k in $kernels; do
        for n in $sizes; do
            if [ "$(elapsed)" -ge "$budget" ]; then
                add_run "{\"kernel\":\"$k\",\"variants\":$n,\"skipped\":\"time budget of ${budget} s spent\"}"
                continue
            fi
            echo "[gpu-check $(elapsed)s] bench --kernel $k --variants $n" >&2
            t0=$(date +%s)
            res=$(timeout "$run_timeout" "$bin" bench --backend gpu --gpu-only --kernel "$k" \
                --variants "$n" --duration "$duration" --repeats "$repeats" --json 2>>"$log")
            rc=$?
            wall=$(($(date +%s) - t0))
            if [ $rc -eq 0 ] && [ -n "$res" ]; then
                add_run "{\"kernel\":\"$k\",\"variants\":$n,\"wall_s\":$wall,\"bench\":$res}"
                [ -z "$adapter" ] && adapter=$(printf '%s' "$res" | sed -n 's/.*"adapter":"\([^"]*\)".*/\1/p')
            else
                add_run "{\"kernel\":\"$k\",\"variants\":$n,\"wall_s\":$wall,\"error\":$(jstr "exit $rc (124: over ${run_timeout} s); see gpu-check.log")}"
            fi
        done
    done
fi

# The CPU figure on the same machine, for comparison (the bench's default 2000 variants).
cpu=null
if $build_ok && [ "$(elapsed)" -lt "$budget" ]; then
    echo "[gpu-check $(elapsed)s] bench --backend cpu" >&2
    c=$(timeout "$run_timeout" "$bin" bench --backend cpu --duration "$duration" --repeats "$repeats" --json 2>>"$log")
    [ -n "$c" ] && cpu=$c
fi

cat >"$json" <<EOF
{"script":"scripts/gpu-check.sh","date":"$(date -u +%Y-%m-%dT%H:%M:%SZ)","host":$(jstr "$(uname -srm), $(nproc) cores"),
"adapter":$(jstr "$adapter"),"build":$build_ok,"accuracy_tests":"$tests_status",
"settings":{"sizes":$(jstr "$sizes"),"kernels":$(jstr "$kernels"),"duration_s":$duration,"repeats":$repeats},
"parity":$parity,
"runs":[$runs],
"cpu":$cpu,
"elapsed_s":$(elapsed)}
EOF
echo "[gpu-check $(elapsed)s] wrote $json" >&2
# Each measured figure beside the prediction of docs/gpu-model.md for its kernel.
if command -v python3 >/dev/null; then
    python3 scripts/gpu_model.py --measured "$json" | tee "$out/gpu-model.txt" >&2 || true
fi
$build_ok && [ "$tests_status" != failed ]
