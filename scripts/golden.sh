#!/usr/bin/env bash
# Byte-for-byte output check for behaviour-preserving moves: runs a fixed set of commands
# (sweeps of every design kind, shards and their merge, plot, sensitivity, simulate --json
# with time histories for every scenario at two rope discretisations, modes, params, the
# paper report and a set of refused inputs) into one folder, with the run's timings
# blanked, so two builds can be compared with `diff -r`.
#
# Usage: scripts/golden.sh record DIR        run the set with target/release/elevib into DIR
#        scripts/golden.sh compare REF NEW   record NEW, then diff it against REF (exit 1 on
#                                            any difference)
# Environment: GOLDEN_BIN (default target/release/elevib), GOLDEN_QUICK=1 skips the two
# slowest items (the 11 264-variant Sobol sweep and the paper report).
set -uo pipefail
cd "$(dirname "$0")/.."
root=$PWD
bin=${GOLDEN_BIN:-$root/target/release/elevib}

record() {
  local out
  out=$(mkdir -p "$1" && cd "$1" && pwd)
  local work
  work=$(mktemp -d)
  # The commands run in a scratch copy of the sweep files so default results/ paths land
  # there, not in the checkout.
  cp -r "$root/sweeps" "$work/sweeps"
  cd "$work" || exit 1
  run() { # name, command...: stdout, stderr and exit code of one command
    local name=$1
    shift
    "$@" >"$out/$name.stdout" 2>"$out/$name.stderr"
    echo $? >"$out/$name.rc"
  }
  run params "$bin" params
  run modes "$bin" modes --json --export "$out/modes"
  run modes_text "$bin" modes
  run convergence "$bin" modes --convergence 3,5,10
  for n in 5 20; do
    for s in eccentric braking rail combined; do
      run "sim_${s}_n$n" "$bin" simulate --scenario "$s" --json --set "hoistway.segments=$n" \
        --out "$out/sim_${s}_n$n.csv" --cycles "$out/sim_${s}_n$n.cycles.csv"
    done
  done
  run sim_text "$bin" simulate --scenario combined
  run sim_travel "$bin" simulate --scenario travel --json --out "$out/sim_travel.csv" \
    --plot "$out/sim_travel.svg"
  run dry_paper "$bin" sweep sweeps/paper.toml --dry-run
  run sweep_paper "$bin" sweep sweeps/paper.toml --out "$out/paper" --backend cpu
  run sweep_lowload "$bin" sweep sweeps/low-load.toml --out "$out/low-load" --backend cpu
  run shard1 "$bin" sweep sweeps/low-load.toml --shard 1/2 --out "$out/shard-1" --backend cpu
  run shard2 "$bin" sweep sweeps/low-load.toml --shard 2/2 --out "$out/shard-2" --backend cpu
  run merge "$bin" merge "$out/shard-1" "$out/shard-2" --out "$out/merged"
  run sweep_design "$bin" sweep sweeps/design-space.toml --out "$out/design" --backend cpu
  cat >morris.toml <<'EOF'
name = "golden-morris"
scenario = "eccentric"
[base]
preset = "paper"
[set]
"sim.duration" = 4.0
"sim.settle" = 1.0
[design]
method = "morris"
trajectories = 12
levels = 4
seed = 3
[[axis]]
key = "car.load"
min = 0.0
max = 1.0
[[axis]]
key = "run.speed"
min = 2.0
max = 6.0
[[axis]]
key = "tension_sheave.mass"
min = 1000.0
max = 1500.0
EOF
  run sweep_morris "$bin" sweep morris.toml --out "$out/morris" --backend cpu
  sed -e 's/count = 1024/count = 64/' sweeps/low-load-sensitivity.toml >small-sobol.toml
  run sweep_sobol_small "$bin" sweep small-sobol.toml --out "$out/sobol-small" --backend cpu
  run sens_small "$bin" sensitivity "$out/sobol-small" --metric stress_max_mpa
  run plot_paper "$bin" plot "$out/paper"
  if [ "${GOLDEN_QUICK:-0}" != 1 ]; then
    run sweep_sobol "$bin" sweep sweeps/low-load-sensitivity.toml --out "$out/sobol" --backend cpu
    run reproduce "$bin" reproduce --out "$out/reproduce"
  fi
  # Refused inputs: the message and exit code are part of the behaviour.
  run bad_key "$bin" simulate --set car.lod=0.5
  run bad_value "$bin" simulate --set car.load=7
  run bad_scenario "$bin" simulate --scenario nope
  run bad_shard "$bin" sweep sweeps/paper.toml --shard 3/2
  run bad_dt "$bin" simulate --set sim.dt=0.02
  run exists "$bin" sweep sweeps/paper.toml --out "$out/paper" --backend cpu
  cd "$root" || exit 1
  rm -rf "$work"
  # Blank what depends on the clock or the scratch folder.
  find "$out" -name summary.json -exec sed -i -E \
    -e 's/"(wall_s|variants_per_s|variant_steps_per_s|cpu_s|estimated_cpu_s)": [0-9.e+-]+/"\1": 0/' {} +
  find "$out" -name .elevib.lock -delete
  # A manifest names the scratch folder (the sweep file relative to the results folder,
  # the shards merged) and the build (a hash of the sources), and its check covers them.
  find "$out" -name manifest.json -exec sed -i -E -e "s#$out#OUT#g" \
    -e 's#"sweep_file_from_folder": "[^"]*"#"sweep_file_from_folder": "F"#' \
    -e 's#"build": "[^"]*"#"build": "B"#' -e 's#"check": "[0-9a-f]+"#"check": "C"#' {} +
  find "$out" -name index.html -exec sed -i -E \
    -e 's#<th>(wall time|variants/s|variant-steps/s)</th><td>[^<]*</td>#<th>\1</th><td>-</td>#' {} +
  find "$out" -name sensitivity.json -exec sed -i -E \
    -e 's/"(read_s|analyse_s)": [0-9.e+-]+/"\1": 0/' {} +
  find "$out" -name '*.stdout' -o -name '*.stderr' | while read -r f; do
    sed -i -E -e "s#$work#WORK#g" -e "s#$out#OUT#g" \
      -e 's/in [0-9.]+ (s|ms)(:| )/in T \1\2/g' \
      -e 's/[0-9.e+]+ variants\/s/R variants\/s/g' \
      -e 's/[0-9.e+]+ variant-steps\/s/R variant-steps\/s/g' \
      -e 's/ETA [0-9]+ s/ETA T s/g' \
      -e 's/[0-9.]+ s of CPU/T s of CPU/g' \
      -e 's/CPU time: [0-9.]+ (s|ms|min|h)( \(estimated [0-9.]+ (s|ms|min|h)\))?/CPU time: T/' "$f"
  done
  find "$out" -type f \( -name '*.stdout' -o -name report.md \) -exec sed -i -E \
    -e 's/Run time [0-9.]+ s\./Run time T s./' -e 's/\(([0-9.]+) s\)$/(T s)/' \
    -e 's/read [0-9.]+ s, estimators \+ bootstrap [0-9.]+ s/read T s, estimators + bootstrap T s/' {} +
  # Progress lines depend on timing; keep the rest.
  find "$out" -name '*.stderr' -exec sed -i -E -e '/^sweep [^:]+: [0-9]+\/[0-9]+ variants/d' {} +
  find "$out" -name '*.stdout' -exec sed -i -E -e "s#\"sweep_file\": \"[^\"]*\"#\"sweep_file\": \"F\"#" {} +
}

case "${1:-}" in
record)
  [ $# -eq 2 ] || { echo "usage: $0 record DIR" >&2; exit 2; }
  rm -rf "$2"
  record "$2"
  ;;
compare)
  [ $# -eq 3 ] || { echo "usage: $0 compare REF NEW" >&2; exit 2; }
  rm -rf "$3"
  record "$3"
  if diff -r "$2" "$3" >"$3.diff"; then
    echo "golden: identical ($(find "$2" -type f | wc -l) files)"
  else
    echo "golden: DIFFERENT, see $3.diff ($(grep -c '^diff\|^Only' "$3.diff") files)"
    exit 1
  fi
  ;;
*)
  echo "usage: $0 record DIR | compare REF NEW" >&2
  exit 2
  ;;
esac
