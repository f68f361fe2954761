#!/usr/bin/env bash
# Copies the files of a finished `polydem paper -o SRC` run that docs/results keeps into
# DEST: the report, steps, experiment files, summaries, tables and figures, and what
# `polydem plot DEST` and `polydem paper -o DEST --report-only` read to redraw the
# figures and rewrite the report (central/paths.csv, reload/reload.csv, every sweep
# unit's summary.json and envelope.csv). Checkpoints, VTK files and the sweep units'
# probe paths are left out (large, and needed only to resume a run).
#   scripts/collect-paper-results.sh /work/paper-full docs/results/paper
set -euo pipefail
src="${1:?usage: collect-paper-results.sh SRC DEST}"
dest="${2:?usage: collect-paper-results.sh SRC DEST}"
if [ ! -f "$src/report.md" ] || grep -q "Incomplete run" "$src/report.md"; then
  echo "collect-paper-results.sh: $src/report.md is missing or marks an incomplete run; finish it first" >&2
  echo "  (polydem paper -o $src --resume)" >&2
  exit 2
fi
files=(
  report.md steps.json
  experiments/central.toml experiments/biaxial.toml experiments/sweep.toml experiments/reload.toml
  central/summary.json central/envelope.csv central/paths.csv central/fig2_envelope.png
  biaxial/run.json biaxial/biaxial.csv biaxial/biaxial.png
  sweep/sweep.csv sweep/sweep_summary.json sweep/fig3_stress_space.png sweep/fig3_directions.png
  reload/summary.json reload/contours.csv reload/reload.csv reload/fig5_reload.png
)
for u in "$src"/sweep/units/*/; do
  name="sweep/units/$(basename "$u")"
  files+=("$name/summary.json")
  [ -f "$u/envelope.csv" ] && files+=("$name/envelope.csv")  # a failed state has no probes
done
for f in "${files[@]}"; do
  if [ ! -f "$src/$f" ]; then
    echo "collect-paper-results.sh: $src/$f is missing" >&2
    exit 2
  fi
done
mkdir -p "$dest"
for f in "${files[@]}"; do
  mkdir -p "$dest/$(dirname "$f")"
  cp "$src/$f" "$dest/$f"
done
echo "copied ${#files[@]} files from $src to $dest"
