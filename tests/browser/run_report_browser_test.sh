#!/usr/bin/env bash
# The pages of `cager report` in a real browser (headless Chromium through
# puppeteer-core, web/report_test.mjs): every coordinate system, both
# solvers, a .cager file, and a page small enough to need quantised and
# subsampled frames. Each page: no console error, no network request, pixels
# drawn, and scrubbing to a frame shows that frame's positions as `cager
# decode` (or `cager unpack`) rebuilds them.
#   run_report_browser_test.sh CAGER WORK SOURCE_DIR
# Exit 77 (skipped) without node, Chromium or puppeteer-core.
set -euo pipefail
cager=$1 work=$2 src=$3
command -v node >/dev/null || { echo "SKIP: no node (scripts/install_deps.sh)"; exit 77; }
[ -d "$src/web/node_modules/puppeteer-core" ] || { echo "SKIP: no puppeteer-core (npm ci --prefix web)"; exit 77; }
if [ -z "${CAGER_CHROMIUM:-}" ] && ! command -v chromium >/dev/null; then
  echo "SKIP: no Chromium (apt-get install chromium, or set CAGER_CHROMIUM)"; exit 77
fi
driver="$src/web/report_test.mjs"
rm -rf "$work"
mkdir -p "$work"
cd "$work"
"$cager" demo -o demo --quiet
in=demo/input
check() {  # page decoded.pc2 [more driver arguments]
  local page=$1 decoded=$2
  shift 2
  echo "== $page"
  node "$driver" --page "$page" --decoded "$decoded" "$@"
}

# The demo's own encode (mvc, maxvol), through `cager report DIR`.
"$cager" report demo/encoded -o demo.html
"$cager" decode --mesh $in/bar.obj --cages demo/encoded/cages.pc2 -o demo.pc2 --quiet
check demo.html demo.pc2 --screenshot report-demo.png

# Every coordinate system with both solvers, through `encode --report`.
for coords in mvc green harmonic; do
  for solver in maxvol lsq; do
    run=$coords-$solver
    "$cager" encode --mesh $in/bar.obj --frames $in/bar.pc2 --cage $in/cage.obj --coords $coords \
      --solver $solver -o $run --report --quiet
    # In an encode folder, decode takes a Green encode's fitted face vectors.
    "$cager" decode --mesh $in/bar.obj --cages $run/cages.pc2 -o $run.pc2 --quiet
    check $run/report.html $run.pc2
  done
done

# A .cager file, measured against the input frames; decoded by unpack alone.
"$cager" encode --mesh $in/bar.obj --frames $in/bar.pc2 --cage $in/cage.obj -o packed --pack demo.cager --quiet
"$cager" report demo.cager --frames $in/bar.pc2 -o cager-file.html
"$cager" unpack demo.cager -o unpacked.pc2 --quiet
check cager-file.html unpacked.pc2 --layout overlay --screenshot report-cager-overlay.png
# Without frames: the decoded animation alone.
"$cager" report demo.cager -o cager-alone.html
check cager-alone.html unpacked.pc2

# A size limit that forces 16-bit positions and a subset of the frames: the
# page says so, and the drawn positions stay within the stated tolerance.
"$cager" report demo/encoded -o small.html --max-mb 1.3
grep -q "quantised to 16 bits" small.html || { echo "FAIL: small.html does not say its positions are quantised"; exit 1; }
grep -q "The page holds" small.html || { echo "FAIL: small.html does not say it holds a subset of the frames"; exit 1; }
check small.html demo.pc2
echo "browser tests: all passed"
