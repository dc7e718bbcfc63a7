#!/usr/bin/env bash
# docs/figures/corrections-{horse-gallop,samba}.png: the frame where each
# capture's plain cage animation errs most (its cage by example of 500
# vertices, --solver lsq), three panels: the input, the plain decode and the
# decode with corrected coordinates (--correct-linf 0.0045), each with its
# deformed cage, rendered headless by Blender (blender/render_frames.py).
# Also corrections-horse-gallop-armpit.png, the three panels cropped to the
# foreleg and chest (with python3-pil; skipped without it).
#   bash scripts/render_correction_figures.sh [BUILD_DIR] [WORK_DIR]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build=${1:-$root/build}
work=${2:-$(mktemp -d)}
data="$root/../shared/data"
command -v blender >/dev/null || { echo "render_correction_figures: blender is not installed"; exit 1; }
for spec in "horse-gallop " "samba :y"; do
  read -r d up <<<"$spec"
  D="$data/$d"
  [ -f "$work/$d-c500.obj" ] || "$build/cager" cage --mesh "$D/reference.obj" --frames "$D/animation.pc2" \
    --vertices 500 -o "$work/$d-c500.obj" --quiet
  for s in plain corrected; do
    # plain: the cages' own coordinates (corrections are on by default); 20
    # regularized directions, the count these figures were made with (the
    # default is 25 for these 500-vertex cages)
    extra=(--spectrum 20 --correct-linf 0)
    [ "$s" = corrected ] && extra=(--spectrum 20 --correct-linf 0.0045)
    "$build/cager" encode --mesh "$D/reference.obj" --frames "$D/animation.pc2" --cage "$work/$d-c500.obj" \
      --solver lsq -o "$work/$d-$s" --quiet "${extra[@]}"
    "$build/cager" decode --mesh "$D/reference.obj" --cages "$work/$d-$s/cages.pc2" -o "$work/$d-$s/decoded.pc2" --quiet
  done
  # The plain encode's worst frame, and a label per panel.
  t=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['linf_worst']['frame'])" "$work/$d-plain/report.json")
  label() {
    python3 - "$1" "$t" "$2" <<'PY'
import json, sys
j = json.load(open(sys.argv[1])); t = int(sys.argv[2])
print(f"{sys.argv[3]}\nframe {t}: Linf {100 * j['per_frame']['linf'][t]:.2f}%, L2 {100 * j['per_frame']['l2'][t]:.3f}%\n"
      f"(whole sequence: Linf max {100 * j['linf_max']:.2f}%, L2 mean {100 * j['l2_mean']:.3f}%)")
PY
  }
  blender --background --factory-startup --python "$root/blender/render_frames.py" -- \
    "$root/docs/figures/corrections-$d.png" "$t$up" \
    "input (with the plain cage animation)" "$D/reference.obj" "$D/animation.pc2" "$work/$d-plain/cage.obj" "$work/$d-plain/cages.pc2" \
    "$(label "$work/$d-plain/report.json" "plain: --solver lsq")" "$D/reference.obj" "$work/$d-plain/decoded.pc2" \
      "$work/$d-plain/cage.obj" "$work/$d-plain/cages.pc2" \
    "$(label "$work/$d-corrected/report.json" "corrected: --correct-linf 0.0045")" "$D/reference.obj" \
      "$work/$d-corrected/decoded.pc2" "$work/$d-corrected/cage.obj" "$work/$d-corrected/cages.pc2"
done
python3 - "$root/docs/figures" <<'PY' || echo "render_correction_figures: no python3-pil, no armpit crop"
import sys
from PIL import Image
d = sys.argv[1]
im = Image.open(f"{d}/corrections-horse-gallop.png")
pw = im.size[0] // 3
crops = [im.crop((pw * i + 330, 230, pw * i + 590, 490)).resize((520, 520)) for i in range(3)]
out = Image.new("RGB", (3 * 520, 520), (205, 205, 205))
for i, c in enumerate(crops):
    out.paste(c, (520 * i, 0))
out.save(f"{d}/corrections-horse-gallop-armpit.png")
PY
