#!/usr/bin/env bash
# The accuracy of the default modal cut-off (docs/model.md 5a) at the default run length:
# a grid of hoistway.position (0, 2, 50, 98, 100 m) x hoistway.segments (5, 20, 40), every
# scenario, the paper preset with its default sim.duration and sim.settle, run with
# sim.f_cut = "auto" (the default) and "none" (the untruncated model, which refuses the
# variants that need more than 1e7 steps). Prints, per metric, the largest difference
# (relative; absolute in MPa for the stresses) and where it is, and the step count's
# max / median per n under the default. Deterministic: the same on every machine.
#
# Usage: scripts/truncation-accuracy.sh [path/to/elevib]   (default target/release/elevib)
set -eu
cd "$(dirname "$0")/.."
bin=${1:-target/release/elevib}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for cut in auto none; do
  cat >"$work/$cut.toml" <<TOML
name = "truncation-$cut"
scenarios = ["eccentric", "braking", "rail", "combined"]
[set]
"sim.f_cut" = "$cut"
[[axis]]
key = "hoistway.segments"
values = [5, 20, 40]
[[axis]]
key = "hoistway.position"
values = [0.0, 2.0, 50.0, 98.0, 100.0]
TOML
  "$bin" sweep "$work/$cut.toml" --out "$work/$cut" --backend cpu --quiet --yes --no-analysis >/dev/null
done
python3 - "$work" <<'PY'
import csv, statistics, sys
rows = lambda d: {r["id"]: r for r in csv.DictReader(open(f"{sys.argv[1]}/{d}/variants.csv"))}
auto, full = rows("auto"), rows("none")
skip = {"id", "hoistway.segments", "hoistway.position", "scenario", "error", "check", "dt", "steps"}
worst, compared = {}, 0
for i, a in auto.items():
    b = full[i]
    if b["error"]:
        continue
    compared += 1
    for k, x in a.items():
        if k in skip or x == "" or b[k] == "":
            continue
        x, y = float(x), float(b[k])
        e = abs(x - y) if k.endswith("_mpa") else abs(x - y) / max(abs(y), 1e-300)
        if e > worst.get(k, (0.0,))[0]:
            worst[k] = (e, a["hoistway.segments"], a["hoistway.position"], a["scenario"])
print(f"{compared} of {len(auto)} variants compared (the rest: the untruncated model needs over 1e7 steps)")
print("| metric | largest difference | n | position (m) | scenario |")
print("|---|---|---|---|---|")
for k, (e, n, z, sc) in sorted(worst.items(), key=lambda kv: -kv[1][0]):
    unit = " MPa" if k.endswith("_mpa") else ""
    print(f"| {k} | {e:.2e}{unit} | {n} | {z} | {sc} |")
for n in ("5", "20", "40"):
    s = [int(r["steps"]) for r in auto.values() if r["hoistway.segments"] == n and r["steps"]]
    print(f"n = {n}: steps max / median under the default {max(s) / statistics.median(s):.2f}")
PY
