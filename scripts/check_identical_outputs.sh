#!/usr/bin/env bash
# Byte identity of encode outputs between two cager binaries: for every
# dataset of ../shared/data, `encode --pack` with default settings (and on
# horse-gallop also --solver lsq, --coords green and --coords harmonic
# --hc-resolution 32) runs with both binaries into temporary folders, and
# cages.pc2, unknowns.npy and the .cager file are compared with cmp.
# Prints a table; exits 1 on any difference, 2 on bad usage.
#
#   scripts/check_identical_outputs.sh BASELINE_CAGER [CAGER]
#
# CAGER defaults to build/cager. Skips cleanly (exit 0) when the data is absent.
set -u

if [[ $# -lt 1 || $# -gt 2 ]]; then
  echo "usage: $0 BASELINE_CAGER [CAGER]" >&2
  exit 2
fi
root="$(cd "$(dirname "$0")/.." && pwd)"
baseline="$1"
candidate="${2:-$root/build/cager}"
data="${CAGER_DATA:-$root/../shared/data}"
for bin in "$baseline" "$candidate"; do
  if [[ ! -x "$bin" ]]; then
    echo "$0: $bin is not an executable" >&2
    exit 2
  fi
done
if [[ ! -d "$data" ]]; then
  echo "no data at $data: nothing compared (skipped)"
  exit 0
fi

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

# Runs: dataset, label, extra encode arguments; horse-gallop's first.
runs=()
for dir in "$data"/horse-gallop/ "$data"/*/; do
  name="$(basename "$dir")"
  [[ -f "$dir/reference.obj" && -f "$dir/animation.pc2" && -f "$dir/cage.obj" ]] || continue
  if [[ "$name" == horse-gallop ]]; then
    [[ " ${runs[*]-} " == *" horse-gallop|default| "* ]] && continue
    runs+=("$name|default|")
    runs+=("$name|lsq|--solver lsq")
    runs+=("$name|green|--coords green")
    runs+=("$name|harmonic32|--coords harmonic --hc-resolution 32")
  else
    runs+=("$name|default|")
  fi
done
if [[ ${#runs[@]} -eq 0 ]]; then
  echo "no dataset in $data: nothing compared (skipped)"
  exit 0
fi

# One encode; prints its exit status.
encode() {
  local bin="$1" dir="$2" out="$3"
  shift 3
  mkdir -p "$out"
  "$bin" encode --mesh "$dir/reference.obj" --frames "$dir/animation.pc2" --cage "$dir/cage.obj" \
    -o "$out/enc" --pack "$out/anim.cager" "$@" >"$out/stdout" 2>"$out/stderr"
  echo $?
}

# "same", "DIFFER", "absent" (in neither run) or "ONE-SIDED".
compare() {
  local a="$1" b="$2"
  if [[ ! -e "$a" && ! -e "$b" ]]; then echo absent
  elif [[ ! -e "$a" || ! -e "$b" ]]; then echo ONE-SIDED
  elif cmp -s "$a" "$b"; then echo same
  else echo DIFFER
  fi
}

status=0
printf '%-18s %-11s %-9s %-10s %-12s %-10s %s\n' dataset run exit cages.pc2 unknowns.npy .cager cager_bytes
for run in "${runs[@]}"; do
  IFS='|' read -r name label extra <<<"$run"
  # shellcheck disable=SC2086 # the extra arguments are words
  rc_a=$(encode "$baseline" "$data/$name" "$work/$name-$label/a" $extra)
  # shellcheck disable=SC2086
  rc_b=$(encode "$candidate" "$data/$name" "$work/$name-$label/b" $extra)
  a="$work/$name-$label/a" b="$work/$name-$label/b"
  pc2=$(compare "$a/enc/cages.pc2" "$b/enc/cages.pc2")
  npy=$(compare "$a/enc/unknowns.npy" "$b/enc/unknowns.npy")
  pack=$(compare "$a/anim.cager" "$b/anim.cager")
  bytes=$( [[ -f "$b/anim.cager" ]] && stat -c %s "$b/anim.cager" || echo -)
  exits="$rc_a/$rc_b"
  printf '%-18s %-11s %-9s %-10s %-12s %-10s %s\n' "$name" "$label" "$exits" "$pc2" "$npy" "$pack" "$bytes"
  if [[ "$rc_a" != "$rc_b" || "$pc2" == DIFFER || "$pc2" == ONE-SIDED || "$npy" == DIFFER ||
        "$npy" == ONE-SIDED || "$pack" == DIFFER || "$pack" == ONE-SIDED ]]; then
    status=1
    if [[ "$rc_a" != 0 || "$rc_b" != 0 ]]; then
      echo "  baseline stderr: $(tail -n 1 "$a/stderr")"
      echo "  candidate stderr: $(tail -n 1 "$b/stderr")"
    fi
  fi
done
if [[ $status -eq 0 ]]; then echo "all outputs identical"; else echo "outputs differ"; fi
exit $status
