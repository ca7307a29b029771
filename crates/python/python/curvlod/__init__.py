"""curvlod: curvature-guided mesh simplification and LOD chains, from numpy arrays.

``curvlod.simplify`` takes the arguments of ``fast_simplification.simplify`` and returns what
it returns (float64 points, int32 triangles, optionally the collapses), so that switching is
a change of import. The work runs in Rust with the GIL released: Python threads run
simplifications side by side.

>>> import numpy as np, curvlod
>>> points, triangles, _ = curvlod.read("bunny.ply")          # doctest: +SKIP
>>> p, t = curvlod.simplify(points, triangles, target_reduction=0.9)  # doctest: +SKIP

Files: ``read``/``write`` (OBJ, PLY, STL, OFF, glTF, GLB in; PLY, OBJ, GLB out), ``lod`` (one
model to an MSFT_lod GLB, what ``curvlod lod`` does) and ``batch`` (an asset library, what
``curvlod batch`` does, here or on a Ray cluster).
"""

from __future__ import annotations

import json
import os
import time
from typing import Any, Dict, Iterable, List, Optional, Sequence, Tuple, Union

import numpy as np

from . import _curvlod
from ._curvlod import Collapses

__version__ = _curvlod.__version__

__all__ = [
    "Collapses",
    "batch",
    "curvature",
    "lod",
    "read",
    "replay",
    "simplify",
    "write",
    "__version__",
]

PathLike = Union[str, "os.PathLike[str]"]


def _points(points: Any, name: str = "points") -> np.ndarray:
    """A float32 ``(n, 3)`` view or copy of ``points``; rejects anything else with ValueError."""
    a = np.asarray(points)
    if a.dtype.kind not in "fiu":
        raise ValueError(f"{name} must be numbers, not {a.dtype}")
    if a.ndim != 2 or a.shape[1] != 3:
        raise ValueError(f"{name} must have shape (n, 3), not {a.shape}")
    if a.shape[0] == 0:
        raise ValueError(f"{name} is empty")
    a = a.astype(np.float32, copy=False)
    if not np.isfinite(a).all():
        row = int(np.argwhere(~np.isfinite(a))[0][0])
        raise ValueError(f"{name}: position {row} is not finite: {a[row].tolist()}")
    return a


def _triangles(triangles: Any, name: str = "triangles") -> np.ndarray:
    """An int64 ``(n, 3)`` view or copy of ``triangles``; rejects anything else with ValueError."""
    a = np.asarray(triangles)
    if a.size == 0 and a.dtype.kind == "f":
        a = a.astype(np.int64)  # an empty list comes as float64
    if a.dtype.kind not in "iu":
        raise ValueError(f"{name} must be integers, not {a.dtype}")
    if a.ndim != 2 or a.shape[1] != 3:
        raise ValueError(f"{name} must have shape (n, 3), not {a.shape}")
    if a.shape[0] == 0:
        raise ValueError(f"{name} is empty")
    if a.dtype == np.uint64 and a.max() > np.iinfo(np.int64).max:
        raise ValueError(f"{name}: index {int(a.max())} is out of range")
    return a.astype(np.int64, copy=False)


def _target_count(
    target_reduction: Optional[float], target_count: Optional[int], n_faces: int
) -> Optional[int]:
    """The triangle count to aim for, as fast_simplification computes it."""
    if target_reduction is not None and target_count is not None:
        raise ValueError("give target_reduction or target_count, not both")
    if target_reduction is not None:
        if not 0.0 <= target_reduction <= 1.0:
            raise ValueError(f"target_reduction must be between 0 and 1, not {target_reduction}")
        return int((1.0 - target_reduction) * n_faces)
    if target_count is not None:
        if target_count < 0:
            raise ValueError(f"target_count must be >= 0, not {target_count}")
        return int(target_count)
    return None


def simplify(
    points: Any,
    triangles: Any,
    target_reduction: Optional[float] = None,
    target_count: Optional[int] = None,
    max_error: Optional[float] = None,
    curvature_weight: float = 0.0,
    radii: Sequence[float] = (0.02, 0.05, 0.1),
    lock_border: bool = False,
    return_collapses: bool = False,
    engine: Optional[str] = None,
):
    """Simplify a triangle mesh by quadric edge collapses, optionally guided by curvature.

    Parameters
    ----------
    points : array_like, (n, 3)
        Positions, any float or integer dtype (used as float32, as mesh files store them).
        Bit-identical positions are welded, as curvlod's file readers do.
    triangles : array_like, (m, 3)
        Indices into ``points``, int32, int64 or any integer dtype.
    target_reduction : float, optional
        Fraction of the triangles to remove: 0.9 keeps 10 %. Or give ``target_count``.
    target_count : int, optional
        Number of triangles to keep.
    max_error : float, optional
        Stop where a collapse would cost more than this, as a fraction of the bounding-box
        diagonal. Alone, simplifies as far as the bound allows.
    curvature_weight : float, default 0
        λ in cost·(1 + λ·w), ``w`` the control-sphere curvature importance in [0, 1]; 0 is
        plain quadric error.
    radii : sequence of float, default (0.02, 0.05, 0.1)
        Control-sphere radii, as fractions of the longest bounding-box side.
    lock_border : bool, default False
        Keep every boundary vertex where it is.
    return_collapses : bool, default False
        Also return the collapses (a :class:`Collapses`; ``numpy.asarray`` of it is the
        ``(n, 2)`` int32 ``[kept, removed]`` array fast_simplification returns), for
        :func:`replay`.
    engine : {None, "greedy", "passes"}, optional
        The decimation engine: ``"greedy"`` (the default) always takes the cheapest collapse
        of the whole mesh next; ``"passes"`` takes collapses in passes, several times faster
        with nearly the same quality.

    Returns
    -------
    points : ndarray, (k, 3) float64
    triangles : ndarray, (l, 3) int32
    collapses : Collapses, only with ``return_collapses``

    Raises
    ------
    ValueError
        Bad shapes or dtypes, empty arrays, NaN or infinite positions, indices out of range,
        options out of range (with the CLI's messages).
    """
    p = _points(points)
    t = _triangles(triangles)
    count = _target_count(target_reduction, target_count, t.shape[0])
    if count is None and max_error is None:
        raise ValueError("give target_reduction, target_count or max_error")
    return _curvlod.simplify(
        p,
        t,
        count,
        None if max_error is None else float(max_error),
        float(curvature_weight),
        [float(r) for r in radii],
        bool(lock_border),
        bool(return_collapses),
        engine,
    )


def replay(points: Any, triangles: Any, collapses: Collapses, count: int):
    """Rebuild the mesh after the collapses of a :func:`simplify` run, stopping at ``count``
    triangles (the longest prefix of collapses that leaves at least ``count``).

    ``points`` and ``triangles`` must be the mesh given to ``simplify``. Returns
    ``(points, triangles)`` as ``simplify`` does; replaying down to the run's own count gives
    its result again, bit for bit.
    """
    if not isinstance(collapses, Collapses):
        raise ValueError("collapses must be the Collapses returned by simplify(return_collapses=True)")
    if count < 0:
        raise ValueError(f"count must be >= 0, not {count}")
    return _curvlod.replay(_points(points), _triangles(triangles), collapses, int(count))


def curvature(
    points: Any, triangles: Any, radii: Sequence[float] = (0.02, 0.05, 0.1), absolute: bool = False
) -> np.ndarray:
    """The control-sphere curvature (1 − goodness of fit of a plane to the surface inside a
    sphere around each vertex) at every point for every radius.

    Returns a ``(len(points), len(radii))`` float32 array; NaN where the measure is undefined.
    ``radii`` are fractions of the longest bounding-box side unless ``absolute``.
    """
    radii = [float(r) for r in radii]
    if not radii:
        raise ValueError("radii is empty")
    return _curvlod.curvature(_points(points), _triangles(triangles), radii, bool(absolute))


def read(path: PathLike) -> Tuple[np.ndarray, np.ndarray, Dict[str, Any]]:
    """Read a mesh file (OBJ, PLY, STL, OFF, glTF, GLB).

    Returns ``(points, triangles, attributes)``: welded positions ``(n, 3)`` float64,
    triangles ``(m, 3)`` int32, and a dict of what else the file holds, per wedge (a corner's
    attributes; seams have several wedges at one position): ``wedge_positions`` (w,),
    ``corners`` (m, 3), ``normals`` (w, 3), ``uvs`` (a list of (w, 2)), ``colors`` (w, 4),
    ``materials`` (m,), ``scalars`` ({name: (n,)}). Absent keys mean absent data.

    Raises OSError when the file cannot be read, ValueError when it is not a valid mesh (the
    message names the file, the line or element, and what is wrong).
    """
    (points, triangles), attributes = _curvlod.read(os.fspath(path))
    return points, triangles, attributes


def write(
    path: PathLike, points: Any, triangles: Any, attributes: Optional[Dict[str, Any]] = None
) -> None:
    """Write a mesh, atomically, as PLY, OBJ or GLB (by the extension). ``attributes`` is the
    dict :func:`read` returns (any subset)."""
    attrs = None
    if attributes:
        attrs = {}
        for key in ("wedge_positions", "materials"):
            if key in attributes:
                attrs[key] = np.ascontiguousarray(attributes[key], dtype=np.int64).reshape(-1)
        if "corners" in attributes:
            attrs["corners"] = _triangles(attributes["corners"], "corners")
        for key in ("normals", "colors"):
            if key in attributes:
                attrs[key] = np.asarray(attributes[key], dtype=np.float32)
        if "uvs" in attributes:
            attrs["uvs"] = [np.asarray(u, dtype=np.float32) for u in attributes["uvs"]]
        if "scalars" in attributes:
            attrs["scalars"] = {
                str(k): np.asarray(v, dtype=np.float32).reshape(-1)
                for k, v in attributes["scalars"].items()
            }
    _curvlod.write(os.fspath(path), _points(points), _triangles(triangles), attrs)


_DEFAULT_JOB: Dict[str, Any] = json.loads(_curvlod.default_job())
# Python's names for the options (radii, as in simplify) and the JSON's (radius, as the CLI's
# --radius).
_ALIASES = {"radii": "radius"}


def _job(options: Dict[str, Any]) -> str:
    job = dict(_DEFAULT_JOB)
    for key, value in options.items():
        name = _ALIASES.get(key, key)
        if name not in job or key == "radius":
            known = ", ".join(sorted(k for k in list(job) + ["radii"] if k != "radius"))
            raise TypeError(f"unknown LOD option {key!r}; the options are: {known}")
        if name in ("ratios", "max_errors", "radius") and value is not None:
            value = [float(v) for v in value]
        job[name] = value
    return json.dumps(job)


def lod(path_in: PathLike, path_out: PathLike, **options: Any) -> Dict[str, Any]:
    """Build a chain of levels of detail for every mesh of ``path_in`` and bundle them into one
    GLB with ``MSFT_lod`` and screen-coverage hints, as ``curvlod lod`` does.

    Options (keyword arguments, with ``curvlod lod``'s defaults): ``ratios`` (1, 0.5, 0.25,
    0.125, 0.0625), ``max_errors`` (None: by ratios), ``curvature_weight`` (0), ``engine``
    ("greedy" or "passes"; default the library's), ``seams`` ("auto", "strict" or
    "permissive"; default "auto"), ``ladder`` (a list of stage names, such as ``["seams",
    "prune", "turn"]``; default empty: the escalation ladder ``--seams auto`` climbs), ``radii``
    (0.02, 0.05, 0.1), ``absolute`` (False), ``split`` (False: also each level alone as
    ``OUT_LOD<k>.glb``), ``resolution`` (1080), ``pixel_error`` (1), ``samples`` (50 000).

    Returns the report as a dict, the JSON ``curvlod lod --json`` prints.
    """
    return json.loads(_curvlod.lod(os.fspath(path_in), os.fspath(path_out), _job(options)))


def batch(
    inputs: Union[PathLike, Iterable[PathLike]],
    out_dir: PathLike,
    executor: str = "local",
    jobs: Optional[int] = None,
    **options: Any,
) -> Dict[str, Any]:
    """Build the LOD GLB and report of every mesh file under ``inputs`` into ``out_dir``, as
    ``curvlod batch`` does: folders recursively, glob patterns, resumable (a file whose record
    matches its bytes and the options is skipped), a failing file recorded while the others go
    on, ``summary.json`` and ``summary.csv`` written.

    executor : {"local", "ray"}
        ``"local"``: this machine, ``jobs`` threads (default: all cores), exactly what
        ``curvlod batch --jobs N`` runs. ``"ray"``: one Ray task per file on the cluster
        ``ray.init()`` connected to (it is called with no arguments if Ray is not initialized
        yet; set ``RAY_ADDRESS`` to choose the cluster). Inputs and ``out_dir`` must then be
        on storage every node sees at the same path. ``jobs`` caps the tasks in flight
        (default: no cap).
    options
        The LOD options of :func:`lod`.

    Returns the summary as a dict (``files``, ``made``, ``skipped``, ``failed``, ``rows``, ...).
    It does not raise for failed files: check ``summary["failed"]``.
    """
    if isinstance(inputs, (str, os.PathLike)):
        inputs = [inputs]
    inputs = [os.fspath(i) for i in inputs]
    out = os.fspath(out_dir)
    job = _job(options)
    if jobs is not None and jobs < 1:
        raise ValueError(f"jobs must be >= 1, not {jobs}")
    if executor == "local":
        n = jobs if jobs is not None else (os.cpu_count() or 1)
        return json.loads(_curvlod.batch_local(inputs, out, job, int(n)))
    if executor == "ray":
        return _batch_ray(inputs, out, job, jobs)
    raise ValueError(f"unknown executor {executor!r}: expected 'local' or 'ray'")


def _batch_ray(inputs: List[str], out: str, job: str, jobs: Optional[int]) -> Dict[str, Any]:
    from . import _ray

    started = time.perf_counter()
    tasks = _curvlod.batch_plan(inputs, out)
    rows, in_flight = _ray.run(tasks, job, jobs)
    return json.loads(
        _curvlod.batch_summary(out, job, in_flight, time.perf_counter() - started, rows)
    )
