"""Independent runs as jobs, executed in this process or in a pool of worker processes.

Every simulation of the reproduction is independent of the others, so
:func:`run_jobs` can spread them over ``workers`` processes (``spawn``ed, so a worker
starts from a clean interpreter and imports only what a job needs). A job is a
module-level function and its arguments; it returns a small, picklable result (a
one-run record or metrics, never a whole batch). The results do not depend on the
number of workers: each job runs the same code on the same inputs.
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Callable, Hashable, Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from contextlib import AbstractContextManager, contextmanager
from dataclasses import dataclass, field

__all__ = ["Job", "Progress", "no_progress", "run_jobs"]

#: ``progress(description, total)`` opens a bar; the callable it yields advances it.
Progress = Callable[[str, int], AbstractContextManager[Callable[[int], None]]]


@contextmanager
def no_progress(description: str, total: int) -> Iterator[Callable[[int], None]]:
    yield lambda done=1: None


@dataclass(frozen=True)
class Job:
    """``fn(*args, **kwargs)``; ``fn`` must be importable (defined at module level)."""

    fn: Callable
    args: tuple = ()
    kwargs: dict = field(default_factory=dict)

    def __call__(self):
        return self.fn(*self.args, **self.kwargs)


def run_jobs(
    jobs: dict[Hashable, Job], workers: int = 1, progress: Progress = no_progress
) -> dict[Hashable, object]:
    """Run every job; returns ``key -> result``. ``workers`` <= 1 runs them here, in
    order; otherwise in that many processes, started in the order given (put the
    longest first)."""
    if int(workers) != workers or workers < 1:
        raise ValueError(f"workers must be a positive integer, got {workers!r}")
    results = {}
    with progress(f"runs ({workers} worker{'s' if workers > 1 else ''})", len(jobs)) as advance:
        if workers == 1:
            for key, job in jobs.items():
                results[key] = job()
                advance(1)
            return results
        context = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(int(workers), mp_context=context) as pool:
            pending = {
                pool.submit(job.fn, *job.args, **job.kwargs): key for key, job in jobs.items()
            }
            for future in as_completed(pending):
                results[pending[future]] = future.result()
                advance(1)
    return {key: results[key] for key in jobs}
