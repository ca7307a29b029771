"""Simplify a trimesh mesh with curvlod, plain and curvature-guided, and save both.

    python examples/trimesh_lods.py [MESH] [--keep 0.1]

Needs `pip install trimesh` (and pillow for textured files). Without MESH it uses a bumpy
icosphere made by trimesh. Prints the triangle counts and how much surface area (and, for a
closed mesh, volume) each result lost.
"""

import argparse

import numpy as np
import trimesh

import curvlod


def bumpy_sphere() -> trimesh.Trimesh:
    m = trimesh.creation.icosphere(subdivisions=6)
    v = m.vertices
    bumps = 1 + 0.08 * np.sin(7 * v[:, 0]) * np.sin(6 * v[:, 1]) * np.sin(5 * v[:, 2])
    return trimesh.Trimesh(v * bumps[:, None], m.faces, process=False)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("mesh", nargs="?")
    parser.add_argument("--keep", type=float, default=0.1, help="fraction of triangles to keep")
    args = parser.parse_args()
    mesh = trimesh.load(args.mesh, force="mesh", skip_materials=True) if args.mesh else bumpy_sphere()

    for name, weight in [("plain", 0.0), ("guided", 4.0)]:
        # The same call as fast_simplification.simplify, plus curvlod's own options.
        points, faces = curvlod.simplify(
            mesh.vertices, mesh.faces, target_reduction=1 - args.keep, curvature_weight=weight
        )
        out = trimesh.Trimesh(points, faces, process=False)
        area = out.area / mesh.area - 1
        volume = f", volume {out.volume / mesh.volume - 1:+.3%}" if mesh.is_watertight else ""
        print(f"{name:>6}: {len(mesh.faces)} -> {len(out.faces)} triangles, area {area:+.3%}{volume}")
        out.export(f"simplified-{name}.ply")
        print(f"        wrote simplified-{name}.ply")


if __name__ == "__main__":
    main()
