#!/usr/bin/env bash
# Regenerates the stored reference data of the physics regressions (docs/testing.md):
#   tests/data/biaxial_reference.json  <-  polydem biaxial tests/data/small_biaxial.toml
# Run it only when a change of the model is intended, and say why in the commit message;
# the test (Experiments.BiaxialCurveMatchesReferenceAndIsPhysical) then compares to it.
#
# With --spread it writes nothing and measures instead how far round-off alone moves the
# biaxial curve, which sets the tolerance of that test (docs/testing.md, "Reference
# data"): the sample's `shrink` moved by -2..+2 ulp (a perturbation at the level of
# round-off: the dynamics is chaotic and amplifies it); per run it prints the largest
# deviation of eps_v or eps_gamma from the unperturbed run, relative to the stage's
# |(eps_v, eps_gamma)|.
# Usage: scripts/regenerate-references.sh [--spread] [build-dir]   (default: build)
set -euo pipefail
cd "$(dirname "$0")/.."
spread=0
if [ "${1:-}" = "--spread" ]; then spread=1; shift; fi
build="${1:-build}"
cmake --build "$build" --target polydem
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
if [ $spread = 1 ]; then
  for k in -2 -1 0 1 2; do
    v=$(/usr/bin/python3 -c "import math; x = 0.99
for _ in range(abs($k)): x = math.nextafter(x, 2.0 if $k > 0 else 0.0)
print(repr(x))")
    sed "s/^shrink = 0.99\b.*/shrink = $v/" tests/data/small_biaxial.toml > "$out/s$k.toml"
    grep -q "^shrink = $v" "$out/s$k.toml"
    "$build/polydem" biaxial "$out/s$k.toml" -q -o "$out/o$k" > "$out/log$k" 2>&1 &
  done
  wait
  /usr/bin/python3 - "$out" <<'PY'
import csv, math, sys
d = sys.argv[1]
def load(k):
    rows = [l for l in open(f"{d}/o{k}/biaxial.csv") if not l.startswith("#")]
    return [(float(r["eps_v"]), float(r["eps_gamma"])) for r in csv.DictReader(rows)]
base = load(0)
worst = 0.0
for k in (-2, -1, 1, 2):
    run = load(k)
    if len(run) != len(base):
        print(f"{k:+d} ulp: {len(run)} stages instead of {len(base)}")
        continue
    devs = [max(abs(a - x), abs(b - y)) / math.hypot(x, y) for (a, b), (x, y) in zip(run, base) if math.hypot(x, y) > 0]
    worst = max(worst, max(devs))
    print(f"{k:+d} ulp: largest deviation {100 * max(devs):.2f} % of the stage strain")
print(f"round-off spread: {100 * worst:.2f} %")
PY
  exit 0
fi
"$build/polydem" biaxial tests/data/small_biaxial.toml -q -o "$out"
python3 - "$out" > tests/data/biaxial_reference.json.tmp <<'PY'
import csv, json, sys
d = sys.argv[1]
rows = [l for l in open(f"{d}/biaxial.csv") if not l.startswith("#")]
run = json.load(open(f"{d}/run.json"))
stages = [{"stage": int(r["stage"]), "q_over_p": float(r["q_over_p"]), "eps_v": float(r["eps_v"]),
           "eps_gamma": float(r["eps_gamma"]), "contacts": int(r["contacts"]), "sliding": int(r["sliding"])}
          for r in csv.DictReader(rows)]
print(json.dumps({
    "generated_by": "scripts/regenerate-references.sh",
    "command": "polydem biaxial tests/data/small_biaxial.toml -q -o DIR",
    "tolerances": "stage count and peak q/p exact; eps_v, eps_gamma to 3.5 % of |(eps_v, eps_gamma)| of the stage (twice the round-off spread, scripts/regenerate-references.sh --spread)",
    "status": run["status"],
    "peak_q_over_p": run["peak_q_over_p"],
    "failure_reason": run["failure_reason"],
    "steps": run["steps"],
    "state_hash": run["state_hash"],
    "stages": stages,
}, indent=2))
PY
mv tests/data/biaxial_reference.json.tmp tests/data/biaxial_reference.json
echo "wrote tests/data/biaxial_reference.json"
