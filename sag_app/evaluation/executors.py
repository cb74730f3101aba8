"""Where the runs of a bench execute: local worker processes or a Ray cluster.

An executor takes the run tasks and yields ``(index, outcome)`` as each run finishes, in
completion order. An outcome is the metrics the bench keeps, or an ``error`` row: ``simulation``
when the run raised a :class:`SagError`, ``crash`` when its worker (or its vision process) died,
ran out of memory or filled the disk: those say nothing of the scenario and ``--resume`` runs
them again. A dead worker is its own run's crash only (:mod:`sag_app.evaluation.run_pool`). Both
executors call the same :func:`run_one`, in a fresh interpreter, so the same task gives the same
``state_hash``.

When the runs fill the cores (``jobs`` at least the CPUs this process may use, and always on
Ray, which gives each run one CPU), each run renders its camera frames on its own sim thread
(``camera.worker=inline``) unless its overrides choose the worker: a vision process per run
would only share the same cores and add its pipe and its waits (measured: 8-11 % shorter
sweeps at ``--jobs 2`` on 2 cores). Inline and process workers give the same ``state_hash``.
"""

from __future__ import annotations

import logging
import os
import subprocess
import sys
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from enum import Enum
from pathlib import Path
from typing import Any, Literal

from sag_app.config import override_key
from sag_app.errors import ConfigError, SagError, is_environmental
from sag_app.evaluation.run_pool import WorkerDied, run_jobs
from sag_app.evaluation.stats import SUMMARISED

log = logging.getLogger(__name__)

KEPT = ("success", "failure", "interrupted", "fell", "qp_failures", "state_hash", *SUMMARISED,
        # per push of a servo run, and the arm's peak contact force: read by ``sag ablation``
        "recovery_s", "push_point_displacement_m", "push_stiffness_n_per_m",
        "peak_contact_force_n",
        "flight_within_reach",
        # the run's scheduled faults and the motor that stopped its gait: ``sag report``
        "faults", "gait_stopped",
        # body-world contacts (ground truth) and the recording's check, when the plan records
        "collided_s", "recording_verified")  # fmt: skip

#: a plan that sets this key true records each run's ``run.rrd`` (benches do not, by default)
RECORD_KEY = "record.enabled"


class ExecutorKind(Enum):
    """The backend that runs the simulations."""

    POOL = "pool"
    RAY = "ray"


@dataclass(frozen=True)
class Task:
    """One run: the scenario, its overrides and the (absolute) run directory."""

    index: int
    scenario: str
    overrides: tuple[str, ...]
    out_dir: str


Outcome = dict[str, Any]


def run_one(
    scenario: str, overrides: Sequence[str], out: str, inline_vision: bool = False
) -> Outcome:
    """One run (in a worker); the metrics that the bench keeps, or a ``simulation`` error row.

    ``inline_vision``: the camera on the sim thread, unless ``overrides`` set ``camera.worker``
    (the run's ``replay.json`` then records the override it ran with). A run records its
    ``run.rrd`` only where the overrides set ``record.enabled = true`` (:data:`RECORD_KEY`);
    the recording is then checked with ``rerun rrd verify`` (``recording_verified``), also
    after a failed simulation."""
    from sag_app.app import RunOptions, run_scenario  # sag_app's environment before mujoco
    from sag_app.scenario import load_scenario

    if inline_vision and VISION_WORKER_KEY not in map(override_key, overrides):
        overrides = [*overrides, f"{VISION_WORKER_KEY}=inline"]
    record = RECORD_KEY in map(override_key, overrides)
    try:
        loaded = load_scenario(scenario, list(overrides))
        options = RunOptions(Path(out), record=record, overrides=tuple(overrides))
        metrics = run_scenario(loaded, options)
    except SagError as exc:  # a failed simulation is an outcome, not the bench's end
        row = error_row(exc, "crash" if is_environmental(exc) else "simulation")
        return {**row, **_verified(Path(out), record)}
    except MemoryError as exc:  # the machine's limit, not the scenario's: run it again later
        return error_row(exc, "crash")
    kept = {k: metrics[k] for k in KEPT if k in metrics}
    return {**kept, **_verified(Path(out), record and loaded.record.enabled)}


def _verified(out: Path, recorded: bool) -> dict[str, Any]:
    """``recording_verified``: whether ``rerun rrd verify`` accepts the run's ``run.rrd``
    (False: missing or refused); nothing when the run did not record."""
    if not recorded:
        return {}
    rrd = out / "run.rrd"
    if not rrd.is_file():
        return {"recording_verified": False}
    exe = Path(sys.executable).with_name("rerun")
    cmd = [str(exe) if exe.exists() else "rerun", "rrd", "verify", str(rrd)]
    try:
        proc = subprocess.run(cmd, capture_output=True, timeout=300, check=False)
    except (OSError, subprocess.TimeoutExpired):
        return {"recording_verified": False}
    return {"recording_verified": proc.returncode == 0}


VISION_WORKER_KEY = "camera.worker"


def runs_fill_the_cores(kind: ExecutorKind, jobs: int) -> bool:
    """Whether ``jobs`` runs on ``kind`` leave no core to a vision process of their own."""
    return kind is ExecutorKind.RAY or jobs >= usable_cpus()


def usable_cpus() -> int:
    """The CPUs this process may run on (its affinity mask where the OS has one)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


ErrorKind = Literal["simulation", "crash"]


def error_row(exc: BaseException, kind: ErrorKind) -> Outcome:
    """The outcome of a run that did not finish."""
    return {"error": f"{type(exc).__name__}: {exc}", "error_kind": kind}


def execute(
    kind: ExecutorKind, tasks: Sequence[Task], jobs: int, address: str | None = None
) -> Iterator[tuple[int, Outcome]]:
    """Run the tasks on ``kind``; yield ``(index, outcome)`` in completion order.

    Bad choices (Ray missing, ``address`` without Ray) raise here, before any run starts.

    Raises:
        ConfigError: Ray is not installed, or ``address`` is given for the process pool.
    """
    inline = runs_fill_the_cores(kind, jobs)
    if inline and tasks:
        log.info(
            "the runs fill the cores: each renders its camera inline (unless it sets %s)",
            VISION_WORKER_KEY,
        )
    if kind is ExecutorKind.RAY:
        if address is None or is_loopback(address):
            # Ray otherwise swaps 127.0.0.1 for this machine's network address, for the local
            # node it starts and for the cluster it joins (the switch is read at import)
            os.environ.setdefault("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")
        ray = _import_ray()
        return _ray(ray, tasks, jobs, address, inline) if tasks else iter(())
    if address is not None:
        raise ConfigError("--address needs --executor ray")
    return _pool(tasks, jobs, inline) if tasks else iter(())


def is_loopback(address: str) -> bool:
    """A Ray address ``HOST:PORT`` on this machine's loopback interface."""
    host = address.rsplit(":", 1)[0].strip("[]")
    return host in ("localhost", "::1") or host.startswith("127.")


def _pool(tasks: Sequence[Task], jobs: int, inline: bool) -> Iterator[tuple[int, Outcome]]:
    """The runs on local worker processes; a worker that dies is its run's crash only."""
    work = [(t.index, (t.scenario, t.overrides, t.out_dir, inline)) for t in tasks]
    for index, result in run_jobs(run_one, work, jobs):
        yield index, _pool_outcome(result)


def _pool_outcome(result: Outcome | WorkerDied) -> Outcome:
    if isinstance(result, WorkerDied):  # killed, out of memory, segfault
        return {"error": str(result), "error_kind": "crash"}
    return result


def _ray(
    ray: Any, tasks: Sequence[Task], jobs: int, address: str | None, inline: bool
) -> Iterator[tuple[int, Outcome]]:
    _start_ray(ray, jobs, address)
    try:
        remote = ray.remote(num_cpus=1, max_retries=0)(run_one)
        refs = {remote.remote(t.scenario, t.overrides, t.out_dir, inline): t.index for t in tasks}
        pending = list(refs)
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            for ref in done:
                yield refs[ref], _ray_outcome(ray, ref)
    finally:
        ray.shutdown()


def _import_ray() -> Any:
    try:
        import ray
    except ImportError:
        raise ConfigError(
            "--executor ray needs Ray, an optional extra: pip install -e '.[ray]'"
        ) from None
    return ray


def _start_ray(ray: Any, jobs: int, address: str | None) -> None:
    """Connect to the cluster at ``address``, else start a private local instance."""
    if address is not None:
        log.info("connecting to the Ray cluster at %s", address)
        try:
            ray.init(address=address, log_to_driver=False)
        except (ConnectionError, ValueError) as exc:
            raise ConfigError(f"--address {address}: cannot connect to Ray: {exc}") from None
        return
    # a private instance on this machine: ``jobs`` CPUs, no dashboard, loopback node address
    ray.init(
        address="local",
        num_cpus=max(1, jobs),
        include_dashboard=False,
        log_to_driver=False,
        _node_ip_address="127.0.0.1",
    )


def _ray_outcome(ray: Any, ref: Any) -> Outcome:
    try:
        return dict(ray.get(ref))
    except ray.exceptions.RayTaskError:  # a bug, not an outcome: as in the process pool
        raise
    except ray.exceptions.RayError as exc:  # worker or node died
        return error_row(exc, "crash")
