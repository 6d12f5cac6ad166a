"""Where a sweep's runs execute: a local process pool, or tasks on a Ray cluster.

Each backend yields ``(index, outcome)`` pairs as runs finish, in whatever order they finish.
``local`` spawns ``workers`` processes (each with its own PyBullet client), or runs in this
process with one worker; ``ray`` makes every run a ``ray.remote`` task with ``num_cpus=1`` and
ships the project's source trees to the workers in the job's runtime environment. The local
backend never imports Ray.
"""

from __future__ import annotations

import importlib
import multiprocessing
import os
import socket
import threading
import time
from collections.abc import Iterator, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from pathlib import Path
from typing import Any

from experiments.sweep.runs import Outcome, execute_run
from experiments.sweep.spec import Run, SweepError

__all__ = ["BACKENDS", "PROJECT_PACKAGES", "ray_runtime_env", "run_local", "run_on_ray"]

BACKENDS = ("local", "ray")
PROJECT_PACKAGES = ("uav_nav_env", "policies", "experiments")
"""The source trees Ray's workers are sent (each a package directory, its subpackages in it)."""


def _worker_init(parent: int) -> None:
    """In a local worker: one math thread, and exit as soon as the sweep's process is gone.

    Each worker is one of ``--workers`` processes on the machine's cores, so libraries that
    read ``OMP_NUM_THREADS`` (torch, for a learned policy) get one thread, as Ray gives its
    ``num_cpus=1`` tasks. Without the watch, a worker whose sweep was killed flies on to the
    end of its run with nobody to report to.
    """
    os.environ.setdefault("OMP_NUM_THREADS", "1")

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=watch, daemon=True).start()


def run_local(
    runs: Sequence[Run], workers: int, keep: bool, workdir: str | None
) -> Iterator[tuple[int, Outcome]]:
    """``runs`` on ``workers`` spawned processes, yielding ``(index, outcome)`` as each ends.

    One worker runs them in this process, in order.
    """
    if workers == 1:
        for i, run in enumerate(runs):
            yield i, execute_run(run, keep, workdir)
        return
    context = multiprocessing.get_context("spawn")  # PyBullet clients are per process
    with ProcessPoolExecutor(
        workers, mp_context=context, initializer=_worker_init, initargs=(os.getpid(),)
    ) as pool:
        futures: dict[Future[Outcome], int] = {
            pool.submit(execute_run, run, keep, workdir): i for i, run in enumerate(runs)
        }
        pending = set(futures)
        try:
            while pending:
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                for f in sorted(done, key=futures.__getitem__):
                    yield futures[f], f.result()
        finally:
            for f in pending:
                f.cancel()


def ray_runtime_env(extra: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The runtime environment that ships the package's source trees to Ray's workers."""
    modules = [str(Path(importlib.import_module(p).__file__ or "").parent)
               for p in PROJECT_PACKAGES]  # fmt: skip
    env: dict[str, Any] = {"py_modules": modules, "excludes": ["__pycache__", "*.pyc"]}
    for k, v in (extra or {}).items():
        env[k] = v
    return env


RAY_PROBE_S = 5.0
"""How long a cluster's address may take to answer before a sweep gives up on it, s."""


def _check_reachable(address: str | None) -> None:
    """Refuse a cluster address nothing answers at (``ray.init`` would retry for minutes).

    ``host:port`` and ``ray://host:port`` are probed with one TCP connection; ``auto``,
    ``local`` and None (a local Ray) are Ray's to resolve.
    """
    if not address or address in ("auto", "local"):
        return
    hostport = address.removeprefix("ray://")
    host, sep, port = hostport.rpartition(":")
    if not sep or not port.isdigit() or not host:
        raise SweepError(
            f"Ray address {address!r} is not host:port or ray://host:port (or auto, local)"
        )
    try:
        with socket.create_connection((host.strip("[]"), int(port)), timeout=RAY_PROBE_S):
            pass
    except OSError as err:
        raise SweepError(
            f"no Ray cluster answers at {address!r} ({err}); start one there (ray start "
            "--head) or give no address for a local Ray"
        ) from None


def run_on_ray(
    runs: Sequence[Run], keep: bool, workdir: str | None, address: str | None,
    runtime_env: Mapping[str, Any] | None,
) -> Iterator[tuple[int, Outcome]]:  # fmt: skip
    """``runs`` as Ray tasks, yielding ``(index, outcome)`` as each ends.

    The cluster is the one at ``address`` (default ``RAY_ADDRESS``; with neither, a local Ray).
    """
    try:
        import ray
    except ImportError:
        raise SweepError("--backend ray needs Ray: pip install -e '.[dist]'") from None
    # Local directories can only be shipped at the job level, so the package goes with
    # ray.init; a caller that started Ray itself gives its own runtime environment.
    owned = not ray.is_initialized()
    if owned:
        target = address or os.environ.get("RAY_ADDRESS") or None
        _check_reachable(target)
        ray.init(address=target, runtime_env=ray_runtime_env(runtime_env), log_to_driver=False,
                 include_dashboard=False)  # fmt: skip
    elif address or runtime_env:
        raise SweepError(
            "Ray is already initialised in this process: its address and runtime environment "
            "apply; do not give ray_address or ray_env"
        )
    # execute_run lives in an importable module (never ``__main__``), so Ray sends it by
    # reference and the workers import it from the shipped source.
    task: Any = ray.remote(num_cpus=1)(execute_run)  # Ray's stubs miss default arguments
    refs = {task.remote(run, keep, workdir): i for i, run in enumerate(runs)}
    pending = list(refs)
    try:
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            for ref in done:
                try:
                    outcome = ray.get(ref)
                except ray.exceptions.RayTaskError as err:
                    cause = err.as_instanceof_cause()
                    if isinstance(cause, SweepError):
                        raise SweepError(str(cause).splitlines()[-1]) from None
                    raise
                yield refs[ref], outcome
    finally:
        for ref in pending:
            ray.cancel(ref, force=True)
        if owned:
            ray.shutdown()
