#!/usr/bin/env bash
# The step-count figure of the default modal cut-off (docs/model.md 5a): a sweep of
# hoistway.position over 0..100 m (21 points, 4 s, settle 1 s, paper preset) at n = 5, 20
# and 40, every scenario, with sim.f_cut = "auto" (the default), and at n = 5 with
# sim.f_cut = "none" (the untruncated model; at n = 20 and 40 it needs over 1e7 steps near
# the ends). Prints, per n and scenario, the smallest, median and largest step count and
# max / median. Counts, not times: the same on every machine.
#
# Usage: scripts/truncation-steps.sh [path/to/elevib]   (default target/release/elevib)
set -eu
cd "$(dirname "$0")/.."
bin=${1:-target/release/elevib}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
sweep() { # name cut segments
  cat >"$work/$1.toml" <<TOML
name = "$1"
scenarios = ["eccentric", "braking", "rail", "combined"]
[base]
preset = "paper"
[set]
"sim.duration" = 4.0
"sim.settle" = 1.0
"sim.f_cut" = $2
[[axis]]
key = "hoistway.position"
min = 0.0
max = 100.0
steps = 21
[[axis]]
key = "hoistway.segments"
values = [$3]
TOML
  "$bin" sweep "$work/$1.toml" --out "$work/$1" --backend cpu --quiet >/dev/null
}
sweep auto '"auto"' '5, 20, 40'
sweep none '"none"' '5'
python3 - "$work" <<'PY'
import csv, statistics, sys
from collections import defaultdict
print("| sim.f_cut | n | scenario | steps min | median | max | max / median |")
print("|---|---|---|---|---|---|---|")
for cut in ("auto", "none"):
    groups = defaultdict(list)
    for r in csv.DictReader(open(f"{sys.argv[1]}/{cut}/variants.csv")):
        if not r["error"]:
            groups[(int(r["hoistway.segments"]), r["scenario"])].append(int(r["steps"]))
    for (n, sc), s in sorted(groups.items()):
        m = statistics.median(s)
        print(f"| {cut} | {n} | {sc} | {min(s)} | {m:.0f} | {max(s)} | {max(s) / m:.2f} |")
PY
