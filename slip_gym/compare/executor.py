"""One interface for running independent jobs: serially, on a local process pool, or on
a Ray cluster.

A job is a picklable ``(function, argument)``; every executor returns the results in
job order, and the jobs are deterministic given their arguments, so results do not
depend on the backend.
"""

from __future__ import annotations

import contextlib
import os
import signal
import threading
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor
from typing import Any

from slip_gym.agents.ray_backend import BackendUnavailableError, connect, import_ray

__all__ = ["BACKENDS", "BackendUnavailableError", "Executor", "ProcessExecutor", "RayExecutor",
           "SerialExecutor", "check_backend", "make_executor"]


class Executor(ABC):
    """Runs ``fn(arg)`` for each ``arg``; results come back in order."""

    @abstractmethod
    def map(
        self,
        fn: Callable[[Any], Any],
        args: Sequence[Any],
        progress: Callable[[int], None] | None = None,
    ) -> list[Any]:
        """``[fn(a) for a in args]``; ``progress(1)`` is called as each job ends."""

    def close(self) -> None:  # noqa: B027 - optional hook
        """Release workers."""

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class SerialExecutor(Executor):
    """In this process, one job after another."""

    def map(self, fn, args, progress=None):
        out = []
        for a in args:
            out.append(fn(a))
            if progress:
                progress(1)
        return out


class _Terminated(SystemExit):
    """SIGTERM in a pool worker: raised through the job, so its finally blocks run."""


def _exit_on_terminate(signum: int, frame: Any) -> None:
    raise _Terminated(128 + signum)  # a job's finally blocks run (temporary folders go)


def _run_job(fn: Any, arg: Any) -> Any:
    """``fn(arg)`` in a pool worker; ended by SIGTERM, the worker exits once the job's
    finally blocks have run (the pool would otherwise catch the exit as the job's result
    and keep the worker waiting for more)."""
    try:
        return fn(arg)
    except _Terminated as ended:
        os._exit(int(ended.code))


def _init_worker(slots: Any = None) -> None:
    # Ctrl-C is the pool owner's to handle (it ends the workers with SIGTERM): a worker
    # interrupted on its own would print a traceback of wherever it was
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    # One BLAS/torch thread per worker: the pool already uses every core.
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    if slots is not None:
        # each worker draws its progress bars on its own terminal line, below the pool's
        with slots.get_lock():
            slot = slots.value
            slots.value += 1
        os.environ["TQDM_POSITION"] = str(slot + 1)
    try:
        import torch

        torch.set_num_threads(1)
    except ImportError:  # pragma: no cover - torch is a dependency
        pass
    # from here on SIGTERM ends a job through its finally blocks (before: at once, as
    # there is nothing to clean up)
    signal.signal(signal.SIGTERM, _exit_on_terminate)


class ProcessExecutor(Executor):
    """A local process pool (``spawn``: no state leaks from the parent). Worker ``n``'s
    tqdm bars (a job's own progress) draw on terminal line ``n + 1``."""

    def __init__(self, workers: int | None = None) -> None:
        import multiprocessing

        self.workers = workers or os.cpu_count() or 1
        context = multiprocessing.get_context("spawn")
        self._pool = ProcessPoolExecutor(
            max_workers=self.workers,
            mp_context=context,
            initializer=_init_worker,
            initargs=(context.Value("i", 0),),
        )

    def map(self, fn, args, progress=None):
        # workers start on submit: started with SIGINT ignored, they ignore it from the
        # first instruction on (before their initializer runs)
        with _sigint_ignored():
            futures = [self._pool.submit(_run_job, fn, a) for a in args]
        if progress:
            for f in futures:
                f.add_done_callback(lambda _f: progress(1))
        return [f.result() for f in futures]

    def close(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)

    def __exit__(self, exc_type: Any, *exc: object) -> None:
        if exc_type is not None and issubclass(exc_type, KeyboardInterrupt):
            self.terminate()
        else:
            self.close()

    def terminate(self, grace_seconds: float = 30.0) -> None:
        """Cancel the queued jobs and end the running ones (SIGTERM: their ``finally``
        blocks run; SIGKILL after ``grace_seconds``), without waiting for them."""
        # the pool's own processes (a private attribute; Python 3.14 has terminate_workers)
        processes = list((getattr(self._pool, "_processes", None) or {}).values())
        self._pool.shutdown(wait=False, cancel_futures=True)
        for process in processes:
            process.terminate()
        for process in processes:
            try:
                process.join(grace_seconds)
            except KeyboardInterrupt:  # Ctrl-C again: stop waiting, end it now
                pass
            if process.is_alive():
                process.kill()
                process.join()


@contextlib.contextmanager
def _sigint_ignored() -> Iterator[None]:
    """SIGINT ignored in the block (in the main thread; elsewhere signals cannot be set)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, signal.default_int_handler if previous is None
                      else previous)


class RayExecutor(Executor):
    """Jobs as Ray tasks of one CPU each, spread over the cluster's nodes (Ray's
    ``SPREAD``): ``address=None`` starts a local Ray instance of ``workers`` CPUs,
    ``"auto"``, ``"host:port"`` or ``"ray://host:10001"`` joins a cluster
    (:func:`~slip_gym.agents.ray_backend.connect`: a cluster that is not there is a
    :class:`BackendUnavailableError` naming the address). Every node needs the same
    slip-gym installed."""

    def __init__(self, address: str | None = None, workers: int | None = None) -> None:
        self._ray = import_ray()
        self._owns = connect(address, None if address else workers, what="ray_address")

    def map(self, fn, args, progress=None):
        ray = self._ray
        remote = ray.remote(num_cpus=1, scheduling_strategy="SPREAD")(fn)
        refs = [remote.remote(a) for a in args]
        index = {ref: i for i, ref in enumerate(refs)}
        out: list[Any] = [None] * len(refs)
        pending = list(refs)
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            for ref in done:
                out[index[ref]] = ray.get(ref)
                if progress:
                    progress(1)
        return out

    def close(self) -> None:
        if self._owns:
            self._ray.shutdown()


BACKENDS = ("serial", "process", "ray")


def check_backend(backend: str) -> None:
    """Refuse, before any work, a backend that is unknown or cannot run here
    (:class:`BackendUnavailableError`: ``ray`` without Ray)."""
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; choose one of {BACKENDS}")
    if backend == "ray":
        import_ray()


def make_executor(backend: str, workers: int | None = None,
                  address: str | None = None) -> Executor:
    """``serial``, ``process`` (default for comparisons) or ``ray``."""
    if backend == "serial":
        return SerialExecutor()
    if backend == "process":
        return ProcessExecutor(workers)
    if backend == "ray":
        return RayExecutor(address, workers)
    raise ValueError(f"unknown backend {backend!r}; choose one of {BACKENDS}")
