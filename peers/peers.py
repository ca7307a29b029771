#!/usr/bin/env python3
"""Run curvlod's peers on one mesh at given triangle counts, and write what they made.

The peers are the simplifiers curvlod is measured against. Each runs at the same triangle
counts; each result is written as a binary little-endian PLY, and one JSON file says what ran,
with which settings, how many triangles it reached and how long the simplification took.

Versions (pinned in peers/requirements.txt; peers/setup.sh installs them into .venv-peers):

    numpy                2.4.6
    fast-simplification  0.2.0
    pymeshlab            2025.7.post1   (MeshLab 2025.07)
    meshoptimizer        0.2.30a0       (optional: only for --methods meshoptimizer)

Methods and their exact settings (every parameter not named keeps its default):

    fast-simplification         fast_simplification.simplify(V, F, target_count=N)
                                (agg=7, preserve_border=False)
    fast-simplification-border  the same with preserve_border=True
    pymeshlab-default           meshing_decimation_quadric_edge_collapse(targetfacenum=N)
                                (qualitythr=0.3, preserveboundary=False, preservenormal=False,
                                optimalplacement=True, planarquadric=False, autoclean=True)
    pymeshlab-quality           meshing_decimation_quadric_edge_collapse(targetfacenum=N,
                                preserveboundary=True, preservenormal=True,
                                optimalplacement=True, planarquadric=True, qualitythr=0.3)
    pymeshlab-curvature         compute_scalar_by_discrete_curvature_per_vertex(
                                curvaturetype=T) (T from --curvature-type, default the
                                filter's own 'Mean Curvature'), then the pymeshlab-quality
                                call with qualityweight=True: each vertex quadric is scaled by
                                1 + q^2 (100 - 1), q the curvature mapped to [0, 1]
    meshoptimizer               meshoptimizer.simplify(dest, indices, positions,
                                target_index_count=3N, target_error=1.0, options=0)
                                (target_error 1.0 = the whole model: no error bound)

The default --methods are all but meshoptimizer. "seconds" is the simplification call only
(for pymeshlab-curvature the curvature filter plus the decimation; never loading, converting
or writing), the median of --repeat runs.

With --hausdorff, each result is measured against the original with pymeshlab's
get_hausdorff_distance, both ways (it is one-sided), twice per way: samplevert=True with
sampleface=True (mean, RMS and a max), then samplevert=True with sampleedge=True (a max only:
the distance peaks along creases, where random face points miss the peak by several percent);
"max" is the larger of the two, "max_faces" and "max_edges" each. Both calls use
samplenum=max(--samples, vertices of the sampled mesh) so that every vertex is a sample,
and maxdist = the larger bounding-box diagonal so that no sample is cut off; vertices that no
triangle uses are removed first (meshing_remove_unreferenced_vertices), since they are not
surface. "diagonal" is the original's bounding-box diagonal after that.

Usage:

    python peers/peers.py MESH (--triangles N[,N...] | --ratios R[,R...]) --out DIR
        [--methods M[,M...]] [--repeat K] [--hausdorff] [--samples S]
        [--curvature-type 'Mean Curvature'|'Gaussian Curvature'|'RMS Curvature'|'ABS Curvature']
        [--faces FACES.npy] [--quiet]

MESH is a PLY, OBJ, OFF or STL file (read by pymeshlab), an .npz with arrays "vertices"
(V x 3) and "faces" (F x 3), or a vertices .npy with --faces FACES.npy.

Output: DIR/<stem>.<method>.<N>.ply for every method and target, and DIR/peers.json:

    {"input": ..., "vertices": V, "triangles": F, "versions": {...},
     "results": [{"method", "settings", "target_triangles", "triangles", "vertices",
                  "seconds", "runs", "output", "hausdorff"?: {"diagonal",
                  "original_to_result": {"max", "mean", "rms", "samples", "max_faces",
                                         "max_edges"},
                  "result_to_original": {...}}}]}

Exit codes: 0 done; 2 bad arguments; 3 Python or a package missing (the message says how to
install: `bash peers/setup.sh`); 4 the input cannot be read; 5 a peer failed.
"""

import argparse
import json
import os
import statistics
import sys
import time

EXIT_USAGE = 2
EXIT_MISSING = 3
EXIT_INPUT = 4
EXIT_PEER = 5

MIN_PYTHON = (3, 9)
ALL_METHODS = [
    "fast-simplification",
    "fast-simplification-border",
    "pymeshlab-default",
    "pymeshlab-quality",
    "pymeshlab-curvature",
    "meshoptimizer",
]
DEFAULT_METHODS = ALL_METHODS[:-1]
CURVATURE_TYPES = ["Mean Curvature", "Gaussian Curvature", "RMS Curvature", "ABS Curvature"]

QUALITY_SETTINGS = {
    "preserveboundary": True,
    "preservenormal": True,
    "optimalplacement": True,
    "planarquadric": True,
    "qualitythr": 0.3,
}


def fail(code, message):
    print(f"peers: {message}", file=sys.stderr)
    sys.exit(code)


def import_peers(methods):
    """Imports numpy and the packages the chosen methods need, or exits with EXIT_MISSING."""
    if sys.version_info < MIN_PYTHON:
        fail(EXIT_MISSING, f"Python {'.'.join(map(str, MIN_PYTHON))} or newer is needed, this is {sys.version.split()[0]}")
    needed = ["numpy", "pymeshlab"]
    if any(m.startswith("fast-simplification") for m in methods):
        needed.append("fast_simplification")
    if "meshoptimizer" in methods:
        needed.append("meshoptimizer")
    modules, missing = {}, []
    for name in needed:
        try:
            modules[name] = __import__(name)
        except ImportError as e:
            missing.append(f"{name} ({e})")
    if missing:
        fail(EXIT_MISSING, "missing Python packages: " + ", ".join(missing)
             + f"; this is {sys.executable}. Run `bash peers/setup.sh` and call .venv-peers/bin/python")
    return modules


def versions(modules):
    from importlib import metadata
    out = {"python": sys.version.split()[0]}
    for dist in ["numpy", "fast-simplification", "pymeshlab", "meshoptimizer"]:
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            pass
    return out


def read_mesh(np, pymeshlab, path, faces_path):
    """The mesh at `path` as (vertices float64 V x 3, faces int32 F x 3)."""
    ext = os.path.splitext(path)[1].lower()
    try:
        if ext == ".npz":
            with np.load(path) as data:
                vertices, faces = data["vertices"], data["faces"]
        elif ext == ".npy":
            if faces_path is None:
                fail(EXIT_USAGE, "a vertices .npy needs --faces FACES.npy")
            vertices, faces = np.load(path), np.load(faces_path)
        else:
            ms = pymeshlab.MeshSet()
            ms.load_new_mesh(path)
            m = ms.current_mesh()
            vertices, faces = m.vertex_matrix(), m.face_matrix()
    except (OSError, KeyError, ValueError, pymeshlab.PyMeshLabException) as e:
        fail(EXIT_INPUT, f"cannot read {path}: {e}")
    vertices = np.ascontiguousarray(vertices, dtype=np.float64)
    faces = np.ascontiguousarray(faces, dtype=np.int32)
    if vertices.ndim != 2 or vertices.shape[1] != 3 or faces.ndim != 2 or faces.shape[1] != 3:
        fail(EXIT_INPUT, f"{path}: expected V x 3 vertices and F x 3 triangles, got {vertices.shape} and {faces.shape}")
    if len(faces) == 0:
        fail(EXIT_INPUT, f"{path} has no triangles")
    if faces.min() < 0 or faces.max() >= len(vertices):
        fail(EXIT_INPUT, f"{path}: a triangle index is out of range 0..{len(vertices)}")
    return vertices, faces


def write_ply(np, path, vertices, faces):
    """Binary little-endian PLY: float x y z, then uchar-int vertex_indices lists."""
    header = (
        "ply\nformat binary_little_endian 1.0\ncomment written by curvlod peers/peers.py\n"
        f"element vertex {len(vertices)}\nproperty float x\nproperty float y\nproperty float z\n"
        f"element face {len(faces)}\nproperty list uchar int vertex_indices\nend_header\n"
    )
    face_records = np.empty(len(faces), dtype=[("n", "u1"), ("i", "<i4", (3,))])
    face_records["n"] = 3
    face_records["i"] = faces
    tmp = path + ".tmp"
    with open(tmp, "wb") as f:
        f.write(header.encode("ascii"))
        f.write(np.ascontiguousarray(vertices, dtype="<f4").tobytes())
        f.write(face_records.tobytes())
    os.replace(tmp, path)


def compact(np, vertices, faces):
    """Drops the vertices no triangle uses, renumbering the triangles."""
    used, inverse = np.unique(faces, return_inverse=True)
    return vertices[used], inverse.reshape(faces.shape).astype(np.int32)


def run_method(modules, method, vertices, faces, target, curvature_type):
    """Runs one method once: returns (settings, seconds, result vertices, result faces)."""
    np, pymeshlab = modules["numpy"], modules["pymeshlab"]
    if method.startswith("fast-simplification"):
        fs = modules["fast_simplification"]
        border = method == "fast-simplification-border"
        settings = {"target_count": target, "agg": 7.0, "preserve_border": border}
        start = time.perf_counter()
        v, f = fs.simplify(vertices, faces, target_count=target, preserve_border=border)
        seconds = time.perf_counter() - start
        return settings, seconds, v, f
    if method.startswith("pymeshlab"):
        ms = pymeshlab.MeshSet()
        ms.add_mesh(pymeshlab.Mesh(vertex_matrix=vertices, face_matrix=faces))
        if method == "pymeshlab-default":
            settings = {"targetfacenum": target}
        else:
            settings = {"targetfacenum": target, **QUALITY_SETTINGS}
        if method == "pymeshlab-curvature":
            settings["qualityweight"] = True
        start = time.perf_counter()
        if method == "pymeshlab-curvature":
            ms.compute_scalar_by_discrete_curvature_per_vertex(curvaturetype=curvature_type)
        ms.meshing_decimation_quadric_edge_collapse(**settings)
        seconds = time.perf_counter() - start
        if method == "pymeshlab-curvature":
            settings = {"curvaturetype": curvature_type, **settings}
        m = ms.current_mesh()
        return settings, seconds, m.vertex_matrix(), m.face_matrix()
    if method == "meshoptimizer":
        mo = modules["meshoptimizer"]
        positions = np.ascontiguousarray(vertices, dtype=np.float32)
        indices = np.ascontiguousarray(faces.reshape(-1), dtype=np.uint32)
        dest = np.empty_like(indices)
        settings = {"target_index_count": 3 * target, "target_error": 1.0, "options": 0}
        start = time.perf_counter()
        count = mo.simplify(dest, indices, positions, target_index_count=3 * target, target_error=1.0, options=0)
        seconds = time.perf_counter() - start
        v, f = compact(np, vertices, dest[:count].reshape(-1, 3).astype(np.int64))
        return settings, seconds, v, f
    raise ValueError(method)


def hausdorff(modules, vertices, faces, result_vertices, result_faces, samples):
    """pymeshlab's one-sided Hausdorff both ways between the original and a result."""
    np, pymeshlab = modules["numpy"], modules["pymeshlab"]
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(vertex_matrix=vertices, face_matrix=faces))
    ms.add_mesh(pymeshlab.Mesh(vertex_matrix=np.ascontiguousarray(result_vertices, dtype=np.float64),
                               face_matrix=np.ascontiguousarray(result_faces, dtype=np.int32)))
    # Vertices no triangle uses are not surface, but MeshLab samples every vertex: drop them
    # (the bunny has 1113), as curvlod-metrics does.
    for i in (0, 1):
        ms.set_current_mesh(i)
        ms.meshing_remove_unreferenced_vertices()
    diagonal = max(ms.mesh(0).bounding_box().diagonal(), ms.mesh(1).bounding_box().diagonal())

    def one_way(sampled, target):
        def run(**sampling):
            return ms.get_hausdorff_distance(
                sampledmesh=sampled, targetmesh=target, samplevert=True,
                samplenum=max(samples, ms.mesh(sampled).vertex_number()),
                maxdist=pymeshlab.PureValue(diagonal), **sampling)
        faces = run(sampleface=True)
        edges = run(sampleedge=True)
        return {"max": max(faces["max"], edges["max"]), "mean": faces["mean"], "rms": faces["RMS"],
                "samples": faces["n_samples"], "max_faces": faces["max"], "max_edges": edges["max"]}

    return {
        "diagonal": ms.mesh(0).bounding_box().diagonal(),
        "original_to_result": one_way(0, 1),
        "result_to_original": one_way(1, 0),
    }


def parse_list(text, kind, what):
    try:
        values = [kind(x) for x in text.split(",") if x.strip()]
    except ValueError:
        fail(EXIT_USAGE, f"{what}: expected a comma-separated list, got {text!r}")
    if not values:
        fail(EXIT_USAGE, f"{what}: empty list")
    return values


def main():
    parser = argparse.ArgumentParser(
        description="Run fast-simplification, pymeshlab and meshoptimizer at the same triangle counts.",
        epilog="Example: .venv-peers/bin/python peers/peers.py bunny.ply --ratios 0.1,0.02 --out out/ --hausdorff")
    parser.add_argument("mesh", help="PLY/OBJ/OFF/STL, .npz (vertices, faces), or vertices .npy with --faces")
    target = parser.add_mutually_exclusive_group(required=True)
    target.add_argument("--triangles", help="target triangle counts, comma-separated")
    target.add_argument("--ratios", help="target ratios of the input's triangle count, comma-separated")
    parser.add_argument("--out", required=True, help="output directory (created if missing)")
    parser.add_argument("--methods", default=",".join(DEFAULT_METHODS),
                        help=f"comma-separated, from {', '.join(ALL_METHODS)} (default: all but meshoptimizer)")
    parser.add_argument("--repeat", type=int, default=1, help="runs per method and target; seconds is their median")
    parser.add_argument("--hausdorff", action="store_true", help="measure each result with pymeshlab, both ways")
    parser.add_argument("--samples", type=int, default=100_000, help="face samples for --hausdorff (default 100000)")
    parser.add_argument("--curvature-type", default=CURVATURE_TYPES[0], choices=CURVATURE_TYPES,
                        help="curvature for pymeshlab-curvature (default: the filter's own, Mean Curvature)")
    parser.add_argument("--faces", help="faces .npy when MESH is a vertices .npy")
    parser.add_argument("--quiet", action="store_true", help="print nothing but errors")
    args = parser.parse_args()

    methods = parse_list(args.methods, str, "--methods")
    unknown = [m for m in methods if m not in ALL_METHODS]
    if unknown:
        fail(EXIT_USAGE, f"unknown method(s) {', '.join(unknown)}; known: {', '.join(ALL_METHODS)}")
    if args.repeat < 1 or args.samples < 1:
        fail(EXIT_USAGE, "--repeat and --samples must be at least 1")

    modules = import_peers(methods)
    np = modules["numpy"]
    vertices, faces = read_mesh(np, modules["pymeshlab"], args.mesh, args.faces)
    if args.triangles:
        targets = parse_list(args.triangles, int, "--triangles")
    else:
        targets = [max(1, round(r * len(faces))) for r in parse_list(args.ratios, float, "--ratios")]
    if any(t < 1 for t in targets):
        fail(EXIT_USAGE, "triangle counts must be at least 1")

    os.makedirs(args.out, exist_ok=True)
    stem = os.path.splitext(os.path.basename(args.mesh))[0]
    results = []
    for method in methods:
        for n in targets:
            times = []
            try:
                for _ in range(args.repeat):
                    settings, seconds, v, f = run_method(modules, method, vertices, faces, n, args.curvature_type)
                    times.append(seconds)
            except Exception as e:  # a peer's own failure, whatever its type: say which and stop
                fail(EXIT_PEER, f"{method} at {n} triangles failed: {type(e).__name__}: {e}")
            name = f"{stem}.{method}.{n}.ply"
            write_ply(np, os.path.join(args.out, name), v, f)
            entry = {
                "method": method,
                "settings": settings,
                "target_triangles": n,
                "triangles": int(len(f)),
                "vertices": int(len(v)),
                "seconds": statistics.median(times),
                "runs": len(times),
                "output": name,
            }
            if args.hausdorff:
                entry["hausdorff"] = hausdorff(modules, vertices, faces, v, f, args.samples)
            results.append(entry)
            if not args.quiet:
                print(f"{method:28} {n:>9} -> {len(f):>9} triangles  {entry['seconds']:.3f} s", file=sys.stderr)

    report = {
        "input": os.path.abspath(args.mesh),
        "vertices": int(len(vertices)),
        "triangles": int(len(faces)),
        "versions": versions(modules),
        "results": results,
    }
    path = os.path.join(args.out, "peers.json")
    with open(path + ".tmp", "w") as f:
        json.dump(report, f, indent=2)
    os.replace(path + ".tmp", path)
    if not args.quiet:
        print(f"wrote {path}", file=sys.stderr)


if __name__ == "__main__":
    main()
