#!/usr/bin/env bash
# docs/figures/untangle-{horse-gallop,samba}.png: a frame of each capture
# whose cage animation folds, decoded mesh (with its corrected coordinates)
# and deformed cage, for the 500-vertex cage by example: the default encode
# (before) and the encode with --untangle (after), rendered headless by
# Blender (blender/render_frames.py). The frame is the one with the most
# crossing face pairs among those --untangle makes valid.
#   bash scripts/render_untangle_figures.sh [BUILD_DIR] [WORK_DIR]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build=${1:-$root/build}
work=${2:-$(mktemp -d)}
data="$root/../shared/data"
command -v blender >/dev/null || { echo "render_untangle_figures: blender is not installed"; exit 1; }
for spec in "horse-gallop " "samba :y"; do
  read -r d up <<<"$spec"
  D="$data/$d"
  cage="$work/$d-500.obj"
  "$build/cager" cage --mesh "$D/reference.obj" --frames "$D/animation.pc2" --vertices 500 -o "$cage" --quiet
  for s in before after; do
    extra=()
    [ "$s" = after ] && extra+=(--untangle)
    "$build/cager" encode --mesh "$D/reference.obj" --frames "$D/animation.pc2" --cage "$cage" \
      -o "$work/$d-$s" --quiet "${extra[@]}"
    # in the encode folder, decode applies its corrections.json
    "$build/cager" decode --mesh "$D/reference.obj" --cages "$work/$d-$s/cages.pc2" -o "$work/$d-$s/decoded.pc2" \
      --quiet
  done
  t=$(python3 - "$work/$d-before/report.json" "$work/$d-after/report.json" <<'PY'
import json, sys
b = json.load(open(sys.argv[1]))["validity"]["per_frame"]
a = json.load(open(sys.argv[2]))["validity"]["per_frame"]
made_valid = [t for t in range(len(a["outside"]))
              if a["outside"][t] == 0 and a["self_intersections"][t] == 0 and a["folded"][t] == 0]
print(max(made_valid, key=lambda t: (b["self_intersections"][t], b["outside"][t], -t)))
PY
)
  args=()
  for s in before after; do
    label=$(python3 - "$work/$d-$s/report.json" "$t" "$s" <<'PY'
import json, sys
j = json.load(open(sys.argv[1])); t = int(sys.argv[2]); pf = j["validity"]["per_frame"]
name = {"before": "before: the default encode", "after": "after: --untangle"}[sys.argv[3]]
print(f"{name}\nframe {t}: {pf['outside'][t]} points outside, {pf['self_intersections'][t]} crossing face pairs;\n"
      f"frames invalid {j['validity']['frames_invalid']} of {j['frames']}; Linf max {100 * j['linf_max']:.2f}%")
PY
)
    args+=("$label" "$D/reference.obj" "$work/$d-$s/decoded.pc2" "$work/$d-$s/cage.obj" "$work/$d-$s/cages.pc2")
  done
  blender --background --factory-startup --python "$root/blender/render_frames.py" -- \
    "$root/docs/figures/untangle-$d.png" "$t$up" "${args[@]}"
done
