#!/usr/bin/env bash
# Is the cage animation a valid cage in every frame? One markdown row per
# encode: the worst frame's points outside the deformed cage, points in its
# folds and self-intersecting face pairs (input frames), the frames with any,
# the jitter ratio, edge stretch p95, mean L2 and max Linf (% of the diagonal).
#   scripts/validity_table.sh [-b CAGER] [-d DATA] [-o OUT] [-s "maxvol lsq"]
#       [-c "cage auto400"] [-t "LABEL=flags;LABEL=flags"] DATASET...
# A cage is `cage` (the dataset's cage.obj) or `autoN` (built once with
# `cager cage --vertices N`, kept as OUT/DATASET-autoN.obj). Each -t entry is
# a label and the encode flags it adds (e.g. "rot=--term rotated --reg global --mu 0.1").
# Needs jq.
set -euo pipefail
cd "$(dirname "$0")/.."
cager=build/cager data=../shared/data out=/tmp/cager-validity
solvers="maxvol lsq" cages="cage auto400" terms="default="
while getopts b:d:o:s:c:t: opt; do
  case $opt in
    b) cager=$OPTARG ;; d) data=$OPTARG ;; o) out=$OPTARG ;;
    s) solvers=$OPTARG ;; c) cages=$OPTARG ;; t) terms=$OPTARG ;;
    *) exit 2 ;;
  esac
done
shift $((OPTIND - 1))
(($#)) || set -- horse-gallop samba
mkdir -p "$out"
echo "| dataset | cage | V | solver | term | outside max | folded max | self-int. max | frames invalid | jitter ratio | stretch p95 | L2 mean | Linf max |"
echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|"
IFS=';' read -r -a term_list <<<"$terms"
for ds in "$@"; do
  for cage in $cages; do
    case $cage in
      cage) obj=$data/$ds/cage.obj ;;
      auto*) obj=$out/$ds-$cage.obj
        [[ -f $obj ]] || "$cager" cage --mesh "$data/$ds/reference.obj" --vertices "${cage#auto}" -o "$obj" -q \
          >"$obj.log" 2>&1 ;;
    esac
    for solver in $solvers; do
      for entry in "${term_list[@]}"; do
        label=${entry%%=*} flags=${entry#*=}
        dir=$out/$ds-$cage-$solver-$label
        # shellcheck disable=SC2086
        "$cager" encode --mesh "$data/$ds/reference.obj" --frames "$data/$ds/animation.pc2" --cage "$obj" \
          --solver "$solver" $flags -o "$dir" -q >"$dir.log" 2>&1 ||
          { echo "| $ds | $cage | - | $solver | $label | failed: see $dir.log |"; continue; }
        jq -r --arg ds "$ds" --arg cage "$cage" --arg lab "$label" '
          "| \($ds) | \($cage) | \(.cage_vertices) | \(.solver) | \($lab) | \(.validity.outside_max) | " +
          "\(.validity.folded_max) | \(.validity.self_intersections_max) | \(.validity.frames_invalid) of \(.frames) | " +
          "\(.jitter_ratio * 100 | round / 100) | \(.edge_stretch_p95 * 1000 | round / 1000) | " +
          "\(.l2_mean * 100 | . * 1000 | round / 1000)% | \(.linf_max * 100 | . * 100 | round / 100)% |"' "$dir/report.json"
      done
    done
  done
done
