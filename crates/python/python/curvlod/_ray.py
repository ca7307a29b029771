"""The Ray executor of :func:`curvlod.batch`: one Ray task per file.

Each task runs the same Rust function as a local batch's worker (``_curvlod.batch_one``) on
one thread (it asks Ray for one CPU), so a file's outputs are the same bytes whichever
executor made them. The driver gathers the rows and writes the summary.
"""

from __future__ import annotations

from typing import List, Optional, Sequence, Tuple

import ray

from . import _curvlod


@ray.remote(num_cpus=1)
def _lod_one(task: Tuple[str, str, str], job: str) -> str:
    from curvlod import _curvlod as native

    inp, out, record = task
    return native.batch_one(inp, out, record, job, 1)


def run(
    tasks: Sequence[Tuple[str, str, str]], job: str, jobs: Optional[int]
) -> Tuple[List[str], int]:
    """Runs every task on the cluster ``ray.init()`` connects to, at most ``jobs`` at a time
    (default: as many as Ray schedules). Returns the rows (JSON, in the order of ``tasks``) and
    how many tasks could run at once."""
    if not ray.is_initialized():
        ray.init()
    cap = jobs if jobs is not None else len(tasks)
    rows: List[Optional[str]] = [None] * len(tasks)
    pending = {}
    next_task = 0
    while next_task < len(tasks) or pending:
        while next_task < len(tasks) and len(pending) < cap:
            ref = _lod_one.remote(tuple(tasks[next_task]), job)
            pending[ref] = next_task
            next_task += 1
        done, _ = ray.wait(list(pending), num_returns=1)
        for ref in done:
            rows[pending.pop(ref)] = ray.get(ref)
    cpus = int(ray.cluster_resources().get("CPU", 1))
    in_flight = max(1, min(cap, cpus)) if tasks else 1
    return [r for r in rows if r is not None], in_flight
