#!/usr/bin/env bash
# Prints, as a markdown table, every bad input the CLI tests feed the real
# binary and the error it gets: the "[case] rejected: ..." and "[case] warned:
# ..." lines of `ctest -L cli -V`, with the scratch paths shortened. Used to
# write docs/bad_inputs.md; needs a build in ./build.
set -euo pipefail
cd "$(dirname "$0")/.."
log=$(mktemp)
trap 'rm -f "$log"' EXIT
ctest --test-dir build -L cli -V >"$log" 2>&1 || true
# CTest prefixes each line with "<test number>: "; map the numbers to names.
declare -A names
while read -r num name; do names[$num]=$name; done < <(
  sed -n 's/^ *\([0-9]\+\)\/[0-9]\+ Test *#\([0-9]\+\): \([a-z_]\+\) .*/\2 \3/p' "$log")
echo "| test | case | result |"
echo "|---|---|---|"
sed -n 's/^\([0-9]\+\): -- \[\([^]]*\)\] \(rejected\|warned\): \(.*\)$/\1\t\2\t\3\t\4/p' "$log" |
  while IFS=$'\t' read -r num case kind text; do
    text=${text//$PWD\/build\/tests\//}
    text=${text//$PWD\/..\/shared\/data\//data\/}
    text=${text//|/\\|}
    [ "$kind" = warned ] && text="(warning) $text"
    echo "| ${names[$num]:-$num} | $case | \`${text//\`/\'}\` |"
  done
