#!/usr/bin/env bash
# docs/figures/large-cage-horse-gallop.png: horse-gallop encoded on a
# 2,000-vertex automatic cage, frame 9, decoded mesh and deformed cage, with
# the paper's 20 regularized directions (before) and with the default count,
# 5% of the unknowns (after), rendered headless by Blender
# (blender/render_frames.py). docs/benchmarks.md, "The regularized tail
# grows with the cage".
#   bash scripts/render_large_cage_figure.sh [BUILD_DIR] [WORK_DIR]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build=${1:-$root/build}
work=${2:-$(mktemp -d)}
D="$root/../shared/data/horse-gallop"
t=9
command -v blender >/dev/null || { echo "render_large_cage_figure: blender is not installed"; exit 1; }
"$build/cager" cage --mesh "$D/reference.obj" --vertices 2000 -o "$work/cage2000.obj" --quiet
args=()
for s in before after; do
  extra=(--correct-linf 0)  # the cages' own fit, whose cage animation this is about
  [ "$s" = before ] && extra+=(--spectrum 20)
  "$build/cager" encode --mesh "$D/reference.obj" --frames "$D/animation.pc2" --cage "$work/cage2000.obj" \
    -o "$work/$s" --quiet "${extra[@]}"
  "$build/cager" decode --mesh "$D/reference.obj" --cages "$work/$s/cages.pc2" -o "$work/$s/decoded.pc2" --quiet
  label=$(python3 - "$work/$s/report.json" "$t" "$s" <<'PY'
import json, sys
j = json.load(open(sys.argv[1])); t = int(sys.argv[2]); pf = j["validity"]["per_frame"]
r = j["regularization"]
name = {"before": "before: --spectrum 20 (the paper's count)",
        "after": f"after: the default, {r['regularized_directions']} directions (5% of {j['unknowns']})"}[sys.argv[3]]
print(f"{name}\nframe {t}: {pf['outside'][t]} points outside, {pf['self_intersections'][t]} crossing face pairs;\n"
      f"jitter ratio {j['jitter_ratio']:.2f}, L2 mean {100 * j['l2_mean']:.3f}%, Linf max {100 * j['linf_max']:.2f}%")
PY
)
  args+=("$label" "$D/reference.obj" "$work/$s/decoded.pc2" "$work/$s/cage.obj" "$work/$s/cages.pc2")
done
blender --background --factory-startup --python "$root/blender/render_frames.py" -- \
  "$root/docs/figures/large-cage-horse-gallop.png" "$t" "${args[@]}"
