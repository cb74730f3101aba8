"""The tool survives its own faults: a killed vision worker, killed bench workers, a full disk.

Each ends with whole files (a ``metrics.json`` that parses, a recording that verifies) and a
non-zero exit code, never a hang.
"""

from __future__ import annotations

import json
import multiprocessing
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from sag_app.cli import main

RERUN = Path(sys.executable).with_name("rerun")


def verify_recording(path: Path) -> None:
    """``rerun rrd verify`` accepts the file (skipped when the CLI is not installed)."""
    exe = shutil.which("rerun") or (str(RERUN) if RERUN.exists() else None)
    if exe is None:
        return
    proc = subprocess.run([exe, "rrd", "verify", str(path)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr


def _kill_vision_worker_after(wait_s: float, killed_at: list[float], out: Path) -> threading.Thread:
    """A thread that SIGKILLs the run's vision process ``wait_s`` after the run started to step
    (the recording, opened after the camera's worker answered, is in the staging directory)."""

    def kill() -> None:
        deadline = time.monotonic() + 120.0
        while time.monotonic() < deadline:
            workers = [p for p in multiprocessing.active_children() if p.name == "sag-vision"]
            started = list(out.parent.glob(f".{out.name}.staging-*/run.rrd"))
            if workers and workers[0].pid is not None and started:
                time.sleep(wait_s)
                killed_at.append(time.monotonic())
                os.kill(workers[0].pid, signal.SIGKILL)
                return
            time.sleep(0.05)

    thread = threading.Thread(target=kill, daemon=True)
    thread.start()
    return thread


def test_a_killed_vision_worker_stops_the_run_with_whole_files(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    out = tmp_path / "run"
    killed_at: list[float] = []
    thread = _kill_vision_worker_after(1.0, killed_at, out)
    code = main(["run", "sag_bottle", "--duration", "20", "--set", "camera.worker=process",
                 "--out", str(out)])  # fmt: skip
    stopped_at = time.monotonic()
    thread.join(timeout=5.0)
    assert killed_at, "the vision worker never started"
    assert code == 3
    # the sim stops within ~50 ms; closing (mission.png is still drawn) takes about a second more
    assert stopped_at - killed_at[0] < 20.0  # never hangs; the stop time is measured, not asserted
    text = caplog.text
    assert "vision worker process" in text and "killed by SIGKILL" in text
    metrics = json.loads((out / "metrics.json").read_text())
    assert "killed by SIGKILL" in metrics["error"] and metrics["success"] is False
    assert 0.0 < metrics["sim_time_s"] < 20.0 and metrics["interrupted"] is False
    assert (out / "replay.json").exists()
    verify_recording(out / "run.rrd")


class _TruncatedPipe:
    """A pipe whose writer died halfway through a message: it polls ready, its read fails."""

    def poll(self, timeout: float) -> bool:
        return True

    def recv(self) -> object:
        raise OSError("got end of file during message")

    def close(self) -> None:
        pass


def test_a_worker_killed_while_writing_its_answer_is_reported_as_killed() -> None:
    from sag_app.vision.worker import ProcessWorker, VisionWorkerDied

    worker = ProcessWorker()  # no model: the process waits for one
    pid = worker.pid
    assert pid is not None
    os.kill(pid, signal.SIGKILL)
    real, worker._conn = worker._conn, _TruncatedPipe()  # type: ignore[assignment]
    worker._in_flight = 1
    try:
        with pytest.raises(VisionWorkerDied, match="killed by SIGKILL"):
            worker.result()
    finally:
        worker._conn = real
        worker.close()


# --- bench workers --------------------------------------------------------------------------


def job(what: str) -> str:
    """A stub run for the pool: returns, dies as the OOM killer would kill it, or fails."""
    if what == "die":
        os.kill(os.getpid(), signal.SIGKILL)
    if what == "bug":
        raise ValueError("a bug")
    time.sleep(0.2)
    return what


def test_a_dead_pool_worker_is_its_own_run_s_crash_and_the_others_finish() -> None:
    from sag_app.evaluation.run_pool import WorkerDied, run_jobs

    work = [(i, (what,)) for i, what in enumerate(["a", "die", "b", "c", "die", "d"])]
    results = dict(run_jobs(job, work, 2))
    assert sorted(results) == list(range(6))
    assert [results[i] for i in (0, 2, 3, 5)] == ["a", "b", "c", "d"]
    for i in (1, 4):
        died = results[i]
        assert isinstance(died, WorkerDied) and "killed by SIGKILL" in str(died)
    assert not [p for p in multiprocessing.active_children() if p.name.startswith("sag-bench")]


def test_a_failing_job_is_raised_as_before() -> None:
    from sag_app.evaluation.run_pool import JobFailed, run_jobs

    with pytest.raises(JobFailed, match="ValueError: a bug"):
        dict(run_jobs(job, [(0, ("bug",))], 1))


def test_out_of_memory_in_a_run_is_a_crash_to_run_again(monkeypatch: pytest.MonkeyPatch) -> None:
    import sag_app.app
    from sag_app.evaluation.executors import run_one
    from sag_app.evaluation.resume import is_done
    from sag_app.evaluation.stats import is_crash

    def out_of_memory(*_args: object) -> None:
        raise MemoryError

    monkeypatch.setattr(sag_app.app, "run_scenario", out_of_memory)
    row = run_one("settle", [], "/nonexistent/never_written")
    assert row["error_kind"] == "crash" and is_crash(row) and not is_done(row)


def _rows(out: Path) -> list[dict[str, object]]:
    return [json.loads(line) for line in (out / "runs.jsonl").read_text().splitlines()]


def _kill_the_bench_worker_in(out: Path, run: int, killed: list[int]) -> threading.Thread:
    """SIGKILL the (only) pool worker once it has started run ``run`` (its staging exists)."""

    def kill() -> None:
        deadline = time.monotonic() + 180.0
        while time.monotonic() < deadline:
            workers = [p for p in multiprocessing.active_children() if p.name == "sag-bench-0"]
            if workers and workers[0].pid and list(out.glob(f".run_{run:03d}.staging-*")):
                time.sleep(0.3)
                killed.append(workers[0].pid)
                os.kill(workers[0].pid, signal.SIGKILL)
                return
            time.sleep(0.02)

    thread = threading.Thread(target=kill, daemon=True)
    thread.start()
    return thread


def test_a_bench_worker_killed_mid_sweep_is_a_crash_and_resume_reruns_it(tmp_path: Path) -> None:
    out = tmp_path / "bench"
    bench = ["bench", "settle", "--runs", "3", "--jobs", "1", "--duration", "1.5",
             "--out", str(out)]  # fmt: skip
    killed: list[int] = []
    thread = _kill_the_bench_worker_in(out, 1, killed)
    assert main(bench) == 0
    thread.join(timeout=5.0)
    assert killed
    rows = {r["run"]: r for r in _rows(out)}
    assert sorted(rows) == [0, 1, 2]
    assert rows[1]["error_kind"] == "crash" and "killed by SIGKILL" in str(rows[1]["error"])
    assert all("error" not in rows[i] for i in (0, 2))
    summary = json.loads((out / "bench.json").read_text())
    assert summary["stats"]["crashes"] == 1
    finished = {i: (out / f"run_{i:03d}" / "metrics.json").stat().st_mtime_ns for i in (0, 2)}
    assert not (out / "run_001" / "metrics.json").exists()
    assert main([*bench, "--resume"]) == 0
    rows = {r["run"]: r for r in _rows(out)}
    assert all("error" not in row for row in rows.values())
    assert (out / "run_001" / "metrics.json").exists()
    again = {i: (out / f"run_{i:03d}" / "metrics.json").stat().st_mtime_ns for i in (0, 2)}
    assert again == finished  # only the crashed run ran again


def _kill_the_ray_worker_in(out: Path, run: int, killed: list[int]) -> threading.Thread:
    """SIGKILL the Ray worker process running ``run`` (a descendant titled ``ray::run_one``)."""
    psutil = pytest.importorskip("psutil")

    def kill() -> None:
        deadline = time.monotonic() + 300.0
        while time.monotonic() < deadline:
            if list(out.glob(f".run_{run:03d}.staging-*")):
                for proc in psutil.Process().children(recursive=True):
                    try:
                        title = " ".join(proc.cmdline())
                    except psutil.Error:
                        continue
                    if "ray::run_one" in title:
                        time.sleep(0.3)
                        killed.append(proc.pid)
                        os.kill(proc.pid, signal.SIGKILL)
                        return
            time.sleep(0.05)

    thread = threading.Thread(target=kill, daemon=True)
    thread.start()
    return thread


def test_a_ray_worker_killed_mid_sweep_is_a_crash_and_the_others_finish(tmp_path: Path) -> None:
    pytest.importorskip("ray")
    out = tmp_path / "bench"
    bench = ["bench", "settle", "--runs", "3", "--jobs", "1", "--duration", "1.5",
             "--executor", "ray", "--out", str(out)]  # fmt: skip
    killed: list[int] = []
    thread = _kill_the_ray_worker_in(out, 1, killed)
    assert main(bench) == 0
    thread.join(timeout=5.0)
    assert killed
    rows = {r["run"]: r for r in _rows(out)}
    assert sorted(rows) == [0, 1, 2]
    assert rows[1]["error_kind"] == "crash"
    assert all("error" not in rows[i] for i in (0, 2))
    assert main([*bench, "--resume"]) == 0
    assert all("error" not in r for r in _rows(out))


# --- a full disk ----------------------------------------------------------------------------

FSIZE_RUN = """
import resource, signal, sys
signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # writes past the limit fail with EFBIG instead
resource.setrlimit(resource.RLIMIT_FSIZE, (int(sys.argv[1]), int(sys.argv[1])))
from sag_app.cli import main
if __name__ == "__main__":
    sys.exit(main(sys.argv[2:]))
"""


def test_a_full_disk_while_recording_finishes_the_run_and_says_so(tmp_path: Path) -> None:
    script = tmp_path / "limited.py"
    script.write_text(FSIZE_RUN)
    out = tmp_path / "run"
    limit = 400_000  # bytes per file: the recording passes it within a second of sim time
    proc = subprocess.run(
        [sys.executable, str(script), str(limit), "run", "settle", "--duration", "2",
         "--out", str(out)],
        capture_output=True, text=True, timeout=900, env={**os.environ, "MUJOCO_GL": "egl"},
    )  # fmt: skip
    assert proc.returncode == 4, proc.stderr[-2000:]
    assert "the simulation finished (t = 2.000 s)" in proc.stderr
    assert "run.rrd is incomplete" in proc.stderr
    metrics = json.loads((out / "metrics.json").read_text())  # small: it fits under the limit
    assert metrics["sim_time_s"] == 2.0 and "incomplete" in metrics["recording_incomplete"]
    assert (out / "run.rrd").stat().st_size == limit
