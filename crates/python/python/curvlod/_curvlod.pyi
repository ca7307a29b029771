"""Type hints of the native module (the Rust half of curvlod). Use the functions of
``curvlod`` itself: they check and convert their arguments, then call these."""

from typing import Any, Dict, List, Optional, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

class Collapses:
    """The collapses of a ``simplify`` run, for ``replay``. ``numpy.asarray(c)`` is the
    ``(n, 2)`` int32 array of ``[kept, removed]`` position pairs."""

    def __len__(self) -> int: ...
    def __array__(self, dtype: Any = None, copy: Optional[bool] = None) -> npt.NDArray[np.int32]: ...
    @property
    def pairs(self) -> npt.NDArray[np.int32]: ...
    @property
    def positions(self) -> npt.NDArray[np.float64]: ...
    @property
    def errors(self) -> npt.NDArray[np.float32]: ...
    @property
    def triangles_after(self) -> npt.NDArray[np.int64]: ...

def simplify(
    points: npt.NDArray[np.float32],
    triangles: npt.NDArray[np.int64],
    target_count: Optional[int],
    max_error: Optional[float],
    curvature_weight: float,
    radii: List[float],
    lock_border: bool,
    return_collapses: bool,
    engine: Optional[str],
) -> Union[
    Tuple[npt.NDArray[np.float64], npt.NDArray[np.int32]],
    Tuple[npt.NDArray[np.float64], npt.NDArray[np.int32], Collapses],
]: ...
def replay(
    points: npt.NDArray[np.float32],
    triangles: npt.NDArray[np.int64],
    collapses: Collapses,
    count: int,
) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.int32]]: ...
def curvature(
    points: npt.NDArray[np.float32],
    triangles: npt.NDArray[np.int64],
    radii: List[float],
    absolute: bool,
) -> npt.NDArray[np.float32]: ...
def read(
    path: str,
) -> Tuple[Tuple[npt.NDArray[np.float64], npt.NDArray[np.int32]], Dict[str, Any]]: ...
def write(
    path: str,
    points: npt.NDArray[np.float32],
    triangles: npt.NDArray[np.int64],
    attributes: Optional[Dict[str, Any]] = None,
) -> None: ...
def default_job() -> str: ...
def lod(path_in: str, path_out: str, job_json: str) -> str: ...
def batch_plan(inputs: List[str], out_dir: str) -> List[Tuple[str, str, str]]: ...
def batch_one(input: str, output: str, record: str, job_json: str, threads: int) -> str: ...
def batch_local(inputs: List[str], out_dir: str, job_json: str, jobs: int) -> str: ...
def batch_summary(
    out_dir: str, job_json: str, jobs: int, seconds: float, rows_json: List[str]
) -> str: ...
