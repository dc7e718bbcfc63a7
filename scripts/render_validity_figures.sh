#!/usr/bin/env bash
# docs/figures/validity-{horse-gallop,samba}.png: the frame of each capture
# where the cage animation of the provided cage tangles worst (horse-gallop
# frame 18, samba frame 174), decoded mesh and deformed cage, encoded with
# the default settings (before) and with the rotated term (after), rendered
# headless by Blender (blender/render_frames.py).
#   bash scripts/render_validity_figures.sh [BUILD_DIR] [WORK_DIR]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build=${1:-$root/build}
work=${2:-$(mktemp -d)}
data="$root/../shared/data"
command -v blender >/dev/null || { echo "render_validity_figures: blender is not installed"; exit 1; }
for spec in "horse-gallop 18 " "samba 174 :y"; do
  read -r d t up <<<"$spec"
  D="$data/$d"
  args=()
  for s in before after; do
    extra=(--correct-linf 0)  # the cages' own fit (corrections are on by default)
    [ "$s" = after ] && extra+=(--term rotated --reg global --mu 1)
    "$build/cager" encode --mesh "$D/reference.obj" --frames "$D/animation.pc2" --cage "$D/cage.obj" \
      -o "$work/$d-$s" --quiet "${extra[@]}"
    "$build/cager" decode --mesh "$D/reference.obj" --cages "$work/$d-$s/cages.pc2" -o "$work/$d-$s/decoded.pc2" --quiet
    label=$(python3 - "$work/$d-$s/report.json" "$t" "$s" <<'PY'
import json, sys
j = json.load(open(sys.argv[1])); t = int(sys.argv[2]); pf = j["validity"]["per_frame"]
name = {"before": "before: the default fit (--correct-linf 0)", "after": "after: --term rotated --reg global --mu 1"}[sys.argv[3]]
print(f"{name}\nframe {t}: {pf['outside'][t]} points outside, {pf['folded'][t]} in folds,\n"
      f"{pf['self_intersections'][t]} crossing face pairs; L2 mean {100 * j['l2_mean']:.2f}%")
PY
)
    args+=("$label" "$D/reference.obj" "$work/$d-$s/decoded.pc2" "$work/$d-$s/cage.obj" "$work/$d-$s/cages.pc2")
  done
  blender --background --factory-startup --python "$root/blender/render_frames.py" -- \
    "$root/docs/figures/validity-$d.png" "$t$up" "${args[@]}"
done
