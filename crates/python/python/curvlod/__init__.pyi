"""Type hints of the curvlod package (the docstrings are in the module itself)."""

import os
from typing import Any, Dict, Iterable, Optional, Sequence, Tuple, Union, overload, Literal

import numpy as np
import numpy.typing as npt

from ._curvlod import Collapses as Collapses

__version__: str

PathLike = Union[str, os.PathLike[str]]
Points = npt.NDArray[np.float64]
Triangles = npt.NDArray[np.int32]

@overload
def simplify(
    points: npt.ArrayLike,
    triangles: npt.ArrayLike,
    target_reduction: Optional[float] = None,
    target_count: Optional[int] = None,
    max_error: Optional[float] = None,
    curvature_weight: float = 0.0,
    radii: Sequence[float] = (0.02, 0.05, 0.1),
    lock_border: bool = False,
    return_collapses: Literal[False] = False,
    engine: Optional[Literal["greedy", "passes"]] = None,
) -> Tuple[Points, Triangles]: ...
@overload
def simplify(
    points: npt.ArrayLike,
    triangles: npt.ArrayLike,
    target_reduction: Optional[float] = None,
    target_count: Optional[int] = None,
    max_error: Optional[float] = None,
    curvature_weight: float = 0.0,
    radii: Sequence[float] = (0.02, 0.05, 0.1),
    lock_border: bool = False,
    *,
    return_collapses: Literal[True],
    engine: Optional[Literal["greedy", "passes"]] = None,
) -> Tuple[Points, Triangles, Collapses]: ...
def replay(
    points: npt.ArrayLike, triangles: npt.ArrayLike, collapses: Collapses, count: int
) -> Tuple[Points, Triangles]: ...
def curvature(
    points: npt.ArrayLike,
    triangles: npt.ArrayLike,
    radii: Sequence[float] = (0.02, 0.05, 0.1),
    absolute: bool = False,
) -> npt.NDArray[np.float32]: ...
def read(path: PathLike) -> Tuple[Points, Triangles, Dict[str, Any]]: ...
def write(
    path: PathLike,
    points: npt.ArrayLike,
    triangles: npt.ArrayLike,
    attributes: Optional[Dict[str, Any]] = None,
) -> None: ...
def lod(
    path_in: PathLike,
    path_out: PathLike,
    *,
    ratios: Sequence[float] = ...,
    max_errors: Optional[Sequence[float]] = ...,
    curvature_weight: float = ...,
    engine: Literal["greedy", "passes"] = ...,
    radii: Sequence[float] = ...,
    absolute: bool = ...,
    split: bool = ...,
    resolution: float = ...,
    pixel_error: float = ...,
    samples: int = ...,
) -> Dict[str, Any]: ...
def batch(
    inputs: Union[PathLike, Iterable[PathLike]],
    out_dir: PathLike,
    executor: Literal["local", "ray"] = "local",
    jobs: Optional[int] = None,
    *,
    ratios: Sequence[float] = ...,
    max_errors: Optional[Sequence[float]] = ...,
    curvature_weight: float = ...,
    engine: Literal["greedy", "passes"] = ...,
    radii: Sequence[float] = ...,
    absolute: bool = ...,
    split: bool = ...,
    resolution: float = ...,
    pixel_error: float = ...,
    samples: int = ...,
) -> Dict[str, Any]: ...
