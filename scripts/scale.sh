#!/usr/bin/env bash
# Measures the simulation's cost at several particle spacings on the bubble scene, for
# docs/scale.md: particles, neighbours per particle, PCG iterations, wall time per step
# and peak memory (RSS) of `pipeline bench sim`, one line each, as a Markdown table.
#
#   scripts/scale.sh [L0_MM:STEPS ...]      (default: 2:10 1:5 0.7:3)
#
# Each spacing is the `bubble` scene of pipeline.toml with numerics.l0 set and the film
# kept 1.8 l0 thick (as bubble_coarse), in a config written to a temporary folder. The
# program is $PIPELINE, else target/release/pipeline. Run it on an otherwise idle machine:
# the load average is printed with each line.
set -euo pipefail
cd "$(dirname "$0")/.."
pipeline=${PIPELINE:-target/release/pipeline}
[ -x "$pipeline" ] || { echo "scale.sh: no $pipeline: run \`cargo build --release\` or set PIPELINE" >&2; exit 2; }
[ -x /usr/bin/time ] || { echo "scale.sh: /usr/bin/time is missing: apt-get install time" >&2; exit 2; }
[ $# -gt 0 ] || set -- 2:10 1:5 0.7:3

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cp pipeline.toml "$tmp/scale.toml"
for spec in "$@"; do
  mm=${spec%%:*}
  name="scale_${mm/./p}mm"
  python3 - "$mm" "$name" >>"$tmp/scale.toml" <<'PY'
import sys
mm, name = float(sys.argv[1]), sys.argv[2]
print(f'\n[scenes.{name}]\ninherits = "bubble"\ngeometry.film_thickness = {1.8 * mm * 1e-3!r}\nnumerics.l0 = {mm * 1e-3!r}')
PY
done

echo "| l0 (mm) | particles | fluid | wall + dummy | neighbours per particle | PCG iterations per step | s per step | PPE solve s per step | peak RSS (MiB) | load average |"
echo "|---|---|---|---|---|---|---|---|---|---|"
for spec in "$@"; do
  mm=${spec%%:*} steps=${spec##*:}
  name="scale_${mm/./p}mm"
  load=$(cut -d' ' -f1 /proc/loadavg)
  /usr/bin/time -f '%M' -o "$tmp/rss" "$pipeline" bench sim --config "$tmp/scale.toml" --scene "$name" --steps "$steps" --json >"$tmp/out.json"
  python3 - "$mm" "$tmp/out.json" "$(cat "$tmp/rss")" "$load" <<'PY'
import json, sys
mm, path, rss_kb, load = sys.argv[1], sys.argv[2], float(sys.argv[3]), sys.argv[4]
b = json.load(open(path))
n, f = b["particles"], b["fluid_particles"]
print(f"| {mm} | {n:,} | {f:,} | {n - f:,} | {b['neighbours_per_particle']:.1f} | {b['ppe_iterations_per_step']:.0f} "
      f"| {b['s_per_step']:.3g} | {b['ppe_solve_s_per_step']:.3g} | {rss_kb / 1024:,.0f} | {load} |")
PY
done
