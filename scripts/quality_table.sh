#!/usr/bin/env bash
# Accuracy, size and time of encodes on the provided datasets, one markdown
# table row per run: dataset, cage, solver, mean L2 and max Linf of the fit
# (% of the bounding-box diagonal), bytes of the --pack file (its bits chosen
# against the 1% budget), the quantised Linf, the solver's time (the
# factorisation stage: every Lawson solve) and the run's wall time (cage
# build, coordinates, measures and packing included).
#   scripts/quality_table.sh [-b CAGER] [-d DATA] [-o OUT] [-s "lsq lawson"]
#                            [-c "cage auto500 auto1000"] [-x "extra flags"] DATASET...
# A cage is `cage` (the dataset's cage.obj), `autoN` (encode --cage auto
# --cage-vertices N) or a path to an OBJ. Each run keeps its folder under OUT
# (OUT/DATASET-CAGE-SOLVER) and its log; rows go to stdout as they finish.
# Needs jq.
set -euo pipefail
cd "$(dirname "$0")/.."
cager=build/cager data=../shared/data out=/tmp/cager-quality
solvers="lsq lawson" cages="cage auto500 auto1000" extra=""
while getopts b:d:o:s:c:x: opt; do
  case $opt in
    b) cager=$OPTARG ;; d) data=$OPTARG ;; o) out=$OPTARG ;;
    s) solvers=$OPTARG ;; c) cages=$OPTARG ;; x) extra=$OPTARG ;;
    *) exit 2 ;;
  esac
done
shift $((OPTIND - 1))
(($#)) || set -- horse-gallop samba elastic-cow dance
mkdir -p "$out"
echo "| dataset | cage | V | solver | L2 mean | Linf max | bytes | Linf packed | solve s | total s | solves |"
echo "|---|---|---|---|---|---|---|---|---|---|---|"
for ds in "$@"; do
  for cage in $cages; do
    case $cage in
      cage) cage_args=(--cage "$data/$ds/cage.obj") ;;
      auto*) cage_args=(--cage auto --cage-vertices "${cage#auto}") ;;
      *) cage_args=(--cage "$cage") ;;
    esac
    for solver in $solvers; do
      name=$ds-$(basename "$cage" .obj)-$solver
      dir=$out/$name
      # shellcheck disable=SC2086
      "$cager" encode --mesh "$data/$ds/reference.obj" --frames "$data/$ds/animation.pc2" \
        "${cage_args[@]}" --solver "$solver" $extra --pack "$dir.cager" -o "$dir" -q \
        >"$dir.log" 2>&1 || { echo "| $ds | $cage | - | $solver | failed: see $dir.log |"; continue; }
      jq -r --arg ds "$ds" --arg cage "$cage" '
        "| \($ds) | \($cage) | \(.cage_vertices) | \(.solver) | \(.l2_mean * 100 | . * 1000 | round / 1000)% | " +
        "\(.linf_max * 100 | . * 100 | round / 100)% | \(.pack.bytes) | " +
        "\(.pack.linf_max_quantised * 100 | . * 100 | round / 100)% | \(.timings_ms.factorisation / 1000 | round) | \(.timings_ms.total / 1000 | round) | " +
        "\(if .lawson then "\(.lawson.solves) (best \(.lawson.best))" else "1" end) |"' "$dir/report.json"
    done
  done
done
