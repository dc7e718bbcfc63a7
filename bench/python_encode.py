#!/usr/bin/env python3
"""Encode from Python against `cager encode`, on the same inputs and settings.

    PYTHONPATH=build/python /usr/bin/python3 bench/python_encode.py [DATASET] [--runs N] [--cli build/cager]

DATASET: a folder with reference.obj, animation.pc2 and cage.obj (default
../shared/data/horse-gallop; the script exits 0 with a note when it is absent).
Each run of the CLI is timed by its report.json ("timings_ms" "encode": the
library's encode call) and as a whole process; each Python run times
cager.encode alone, from the call to the returned result. The runs alternate;
the medians are printed, with Python over the CLI.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

import cager


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dataset", nargs="?", default="../shared/data/horse-gallop")
    ap.add_argument("--runs", type=int, default=7)
    ap.add_argument("--cli", default="build/cager")
    a = ap.parse_args()
    files = {k: os.path.join(a.dataset, k) for k in ("reference.obj", "animation.pc2", "cage.obj")}
    if not all(os.path.exists(f) for f in files.values()):
        print(f"{a.dataset}: no reference.obj, animation.pc2, cage.obj; nothing to time")
        return 0

    mesh = cager.read_obj(files["reference.obj"])
    seq = cager.read_pc2(files["animation.pc2"])
    cage = cager.read_obj(files["cage.obj"])
    cager.use_exact_reference(seq, mesh.V, 0)  # as `cager encode` does
    cli_encode, cli_process, py_encode = [], [], []
    # Interleaved, so that a change of the machine's load hits both sides.
    with tempfile.TemporaryDirectory() as out:
        for _ in range(a.runs):
            t = time.perf_counter()
            subprocess.run([a.cli, "encode", "--quiet", "--mesh", files["reference.obj"],
                            "--frames", files["animation.pc2"], "--cage", files["cage.obj"], "-o", out],
                           check=True, capture_output=True)
            cli_process.append(1e3 * (time.perf_counter() - t))
            with open(os.path.join(out, "report.json")) as f:
                cli_encode.append(json.load(f)["timings_ms"]["encode"])
            t = time.perf_counter()
            r = cager.encode(seq, cage.V, cage.F)
            py_encode.append(1e3 * (time.perf_counter() - t))

    c, p = statistics.median(cli_encode), statistics.median(py_encode)
    print(f"{a.dataset}: {seq.points} points, {cage.V.shape[0]} cage vertices, {seq.frames} frames, "
          f"{a.runs} runs each (medians)")
    print(f"  cager encode, the encode stage (report.json): {c:.1f} ms "
          f"(min {min(cli_encode):.1f}); whole process {statistics.median(cli_process):.1f} ms")
    print(f"  cager.encode from Python:                     {p:.1f} ms (min {min(py_encode):.1f})")
    print(f"  Python / CLI: {p / c:.3f}; Linf max {r.measures.linf_max:.3e}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
