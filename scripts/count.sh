#!/usr/bin/env bash
# Instructions per variant-step of the CPU kernel, counted by callgrind: a property of the
# code and the compiler, not of the host's load, so two commits can be compared on any
# machine (the times in the README are not). For n = 5, 20 and 40 (or COUNT_SEGMENTS) the
# driver `examples/count_steps.rs` runs the `elevib bench` model at two step counts, each
# phase in a function of its own; the difference of a phase's two counts over the
# variant-steps between them is its cost per variant-step (per-variant set-up cancels):
#
#   integrate    the RK4 recursion and the outputs the metrics read (a sink observer)
#   metrics      what the metrics accumulator adds to that (its finish excluded)
#   end to end   backend::cpu::run_all per variant-step (n = 5 only: preparation, both
#                phases and each variant's finish), and its fixed part per variant
#   prepare      cpu::prepare_all of the batch per variant (each distinct model once)
#
# Each n is counted for the f64 kernel and the f32 one (`--precision f32`; its lines and
# JSON keys say f32), or for COUNT_PRECISIONS ("f64", "f32", "f64 f32").
#
# The counts repeat to the instruction run after run (one thread, no hashing with a random
# seed on the counted paths); they change with the code, the compiler and its flags.
#
# Usage: scripts/count.sh            (builds the driver; prints one line per n)
#        COUNT_SEGMENTS="5" COUNT_PRECISIONS="f32" scripts/count.sh
#        COUNT_JSON=FILE scripts/count.sh   (also writes the figures as JSON)
set -euo pipefail
cd "$(dirname "$0")/.."
command -v valgrind >/dev/null || { echo "count.sh: valgrind is not installed" >&2; exit 1; }
cargo build --release --quiet --example count_steps
driver=target/release/examples/count_steps
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
segments=${COUNT_SEGMENTS:-"5 20 40"}
precisions=${COUNT_PRECISIONS:-"f64 f32"}

# Runs the driver for n = $1 in precision $2 under callgrind; writes "phase count" lines
# to $work/$1$2.counts and the driver's description of the batch to $work/$1$2.batch.
count() {
  local n=$1 p=$2
  valgrind --tool=callgrind --callgrind-out-file="$work/$n$p.out" \
    --toggle-collect='*count_phase_*' "$driver" "$n" "$p" >"$work/$n$p.batch" 2>"$work/$n$p.log" || {
    cat "$work/$n$p.log" >&2
    return 1
  }
  callgrind_annotate --inclusive=yes "$work/$n$p.out" 2>/dev/null |
    grep -E '^ *[0-9,]+ .*count_steps::count_phase_[a-z_]+ ' |
    sed -E 's/^ *([0-9,]+) .*count_phase_([a-z_]+) .*/\2 \1/; s/,//g' >"$work/$n$p.counts"
}

# The two cores run two counts at once.
for p in $precisions; do
  pids=()
  for n in $segments; do
    count "$n" "$p" &
    pids+=($!)
  done
  for pid in "${pids[@]}"; do wait "$pid"; done
done

json="{"
sep=""
for p in $precisions; do
for n in $segments; do
  tag=""
  key=$n
  if [ "$p" != f64 ]; then
    tag=", $p"
    key="$n-$p"
  fi
  read -r variants short long < <(sed -nE 's/.* ([0-9]+) variants.* ([0-9]+) and ([0-9]+) steps.*/\1 \2 \3/p' "$work/$n$p.batch")
  read -r slots outputs dt < <(sed -nE 's/.* ([0-9]+) slots, ([0-9]+) outputs, dt ([0-9.e+-]+) s.*/\1 \2 \3/p' "$work/$n$p.batch")
  line=$(awk -v n="$n" -v tag="$tag" -v key="$key" -v v="$variants" -v s="$short" -v l="$long" -v slots="$slots" -v outs="$outputs" -v dt="$dt" '
    { c[$1] = $2 }
    END {
      d = v * (l - s)
      integ = (c["integrate_long"] - c["integrate_short"]) / d
      withm = (c["metrics_long"] - c["metrics_short"]) / d
      prep = c["prepare"] / v
      txt = sprintf("count: n = %d%s (%d slots, %d outputs, dt %.4g s, %d variants): integrate %.1f, metrics %.1f, integrate + metrics %.1f", n, tag, slots, outs, dt, v, integ, withm - integ, withm)
      js = sprintf("\"%s\": {\"slots\": %d, \"outputs\": %d, \"dt_s\": %s, \"variants\": %d, \"integrate\": %.1f, \"metrics\": %.1f, \"integrate_and_metrics\": %.1f, \"prepare_per_variant\": %d", key, slots, outs, dt, v, integ, withm - integ, withm, prep)
      if ("end_to_end_long" in c) {
        e2e = (c["end_to_end_long"] - c["end_to_end_short"]) / d
        fixed = (c["end_to_end_short"] - e2e * v * s) / v
        txt = txt sprintf(", end to end %.1f instructions per variant-step (+ %.3g M per variant)", e2e, fixed / 1e6)
        js = js sprintf(", \"end_to_end\": %.1f, \"end_to_end_fixed_per_variant\": %d", e2e, fixed)
      } else {
        txt = txt " instructions per variant-step"
      }
      printf "%s; prepare %.3g M per variant\t%s}\n", txt, prep / 1e6, js
    }' "$work/$n$p.counts")
  echo "${line%%$'\t'*}"
  json+="$sep${line#*$'\t'}"
  sep=", "
done
done
json+="}"
if [ -n "${COUNT_JSON:-}" ]; then
  echo "$json" >"$COUNT_JSON"
fi
