"""How far an encode's coordinate corrections reach: the weights a corrected
point puts on cage vertices far from it, and what that does to a cage edit.

    PYTHONPATH=build/python python3 scripts/correction_reach.py D/reference.obj CAGE.obj OUT/corrections.json

Prints the largest weight, plain (MVC) and corrected, on vertices more than
5, 10 and 20% of the diagonal from a point; the largest move of a point more
than 10% of the diagonal from a vertex grabbed and moved by 1% of the
diagonal; and how far the corrected points leave plain MVC's deformation
under smooth edits (Gaussian bumps of radius 10% of the diagonal on the
cage), relative to the largest vertex move.
"""
import json
import sys

import numpy as np

import cager


def main(mesh_path, cage_path, corrections_path):
    mesh = cager.read_obj(mesh_path)
    cage = cager.read_obj(cage_path)
    P, C = np.asarray(mesh.V), np.asarray(cage.V)
    W = np.asarray(cager.compute_coordinates(C, cage.F, P))
    S = np.zeros_like(W)
    for point, columns, values in json.load(open(corrections_path))["rows"]:
        S[point, columns] += values
    F = W + S
    diag = np.linalg.norm(P.max(0) - P.min(0))
    dist = np.linalg.norm(P[:, None, :] - C[None, :, :], axis=2) / diag
    corrected = np.nonzero(np.abs(S).sum(1))[0]
    print(f"{len(corrected)} points corrected, {int((S != 0).sum())} nonzeros")
    for reach in (0.05, 0.1, 0.2):
        far = dist > reach
        print(f"vertices farther than {100 * reach:.0f}% of the diagonal: largest |weight| plain "
              f"{np.abs(W[far]).max():.3f}, corrected {np.abs(F[far]).max():.3f}")
    far = dist > 0.1
    print(f"a vertex grabbed and moved by 1% of the diagonal moves points farther than 10% from it by at most "
          f"{np.abs(np.where(far, W, 0)).max():.4f}% (plain) and {np.abs(np.where(far, F, 0)).max():.4f}% (corrected)")
    rng = np.random.default_rng(1)
    ratios = []
    for _ in range(50):
        centre = C[rng.integers(len(C))]
        r = 0.1 * diag
        bump = np.exp(-np.sum((C - centre) ** 2, 1) / (2 * r * r))[:, None] * rng.normal(size=3) * 0.02 * diag
        ratios.append(np.linalg.norm(S @ bump, axis=1).max() / np.linalg.norm(bump, axis=1).max())
    ratios = np.array(ratios)
    print(f"smooth edits: corrected points leave plain MVC's deformation by at most {ratios.max():.3f} "
          f"(median {np.median(ratios):.3f}) of the largest vertex move")


if __name__ == "__main__":
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    main(*sys.argv[1:])
