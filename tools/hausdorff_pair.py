#!/usr/bin/env python3
"""Symmetric Hausdorff and RMS distances (pymeshlab, as peers/peers.py measures them) of mesh
files against a reference, in % of the reference's bounding-box diagonal.

    .venv-peers/bin/python tools/hausdorff_pair.py REFERENCE.obj RESULT.obj [RESULT.obj ...]

Faces and vertices are sampled (200 000 samples each way); unreferenced vertices are dropped
first. Positions only: convert glTF files to OBJ first (`curvlod simplify X.glb -o X.obj
--ratio 1 --no-attributes`).
"""
import sys

import pymeshlab


def main():
    if len(sys.argv) < 3:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    reference = sys.argv[1]
    for path in sys.argv[2:]:
        ms = pymeshlab.MeshSet()
        ms.load_new_mesh(reference)
        ms.load_new_mesh(path)
        for i in (0, 1):
            ms.set_current_mesh(i)
            ms.meshing_remove_unreferenced_vertices()
        d = ms.mesh(0).bounding_box().diagonal()
        ways = []
        for a, b in ((0, 1), (1, 0)):
            h = ms.get_hausdorff_distance(sampledmesh=a, targetmesh=b, samplevert=True,
                                          sampleface=True, samplenum=200000,
                                          maxdist=pymeshlab.PureValue(d))
            ways.append((100 * h["max"] / d, 100 * h["RMS"] / d))
        print(f"| {path} | {ms.mesh(1).face_number()} | {max(ways[0][0], ways[1][0]):.3f} "
              f"| {ways[0][1]:.3f} | {ways[1][1]:.3f} |")


if __name__ == "__main__":
    main()
