"""SIGINT and SIGTERM stop a run cleanly: whole files, a verified recording, exit 130 / 143."""

from __future__ import annotations

import json
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import sag_app.app
from sag_app.cli import main
from sag_app.outputs import publish
from sag_app.sim.runner import SimRunner

SMALL_CAMERA = ["--set", "camera.width=64", "--set", "camera.height=48"]
RERUN = Path(sys.executable).with_name("rerun")


def _start(out: Path) -> subprocess.Popen[str]:
    cmd = [sys.executable, "-m", "sag_app.cli", "run", "settle", "--duration", "600"]
    return subprocess.Popen(
        [*cmd, *SMALL_CAMERA, "--out", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _wait_until_stepping(out: Path, proc: subprocess.Popen[str], timeout_s: float = 120) -> None:
    """Until the recording exists in the staging directory (the sim thread has opened)."""
    end = time.monotonic() + timeout_s
    while not list(out.parent.glob(f".{out.name}.staging-*/run.rrd")):
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < end, "the run did not start"
        time.sleep(0.1)
    time.sleep(0.5)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_stops_the_run_with_whole_files(tmp_path: Path, sig: signal.Signals) -> None:
    out = tmp_path / "run"
    proc = _start(out)
    _wait_until_stepping(out, proc)
    proc.send_signal(sig)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 128 + sig, stderr  # not 139 (a segfault at exit), not 1
    assert "Traceback" not in stderr and "interrupted by" in stdout
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["interrupted"] is True and metrics["stop_signal"] == sig.name
    assert 0.0 < metrics["sim_time_s"] < 600.0 and metrics["camera_frames"] > 0
    assert json.loads((out / "replay.json").read_text())["fingerprints"]["scenario"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]  # staging removed
    if RERUN.exists() or shutil.which("rerun"):
        verify = [str(RERUN if RERUN.exists() else "rerun"), "rrd", "verify", str(out / "run.rrd")]
        done = subprocess.run(verify, capture_output=True, text=True, check=False)
        assert done.returncode == 0, done.stderr


class _InterruptedRunner(SimRunner):
    """Receives a SIGINT (through its handler, as from the terminal) after 20 ticks."""

    def _loop(self, start: float) -> None:
        for _ in range(20):
            self.sim.step()
        self._on_signal(signal.SIGINT, None)


def test_an_interrupted_replay_into_its_own_directory_says_so_and_keeps_the_record(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    assert main(["run", "settle", "--set", "camera.enabled=false", "--duration", "0.1",
                 "--out", str(out)]) == 0  # fmt: skip
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    capsys.readouterr()
    monkeypatch.setattr(sag_app.app, "SimRunner", _InterruptedRunner)
    assert main(["replay", str(out), "--out", str(out)]) == 130
    printed = capsys.readouterr().out
    assert "replay interrupted" in printed and "MISMATCH" not in printed
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


def test_sigterm_while_assembling_exits_143_and_keeps_the_earlier_run(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "run"
    fast = ["--set", "camera.enabled=false", "--duration", "0.1", "--no-record"]
    assert main(["run", "settle", *fast, "--out", str(out)]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}

    def terminated(*_args: object) -> None:
        signal.raise_signal(signal.SIGTERM)

    monkeypatch.setattr(sag_app.app, "assemble", terminated)
    handler = signal.getsignal(signal.SIGTERM)
    assert main(["run", "settle", *fast, "--seed", "5", "--out", str(out)]) == 143
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]
    assert signal.getsignal(signal.SIGTERM) is handler  # restored


def test_a_signal_while_publishing_waits_until_every_file_is_in_place(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    staging, out = tmp_path / "staging", tmp_path / "out"
    staging.mkdir()
    out.mkdir()
    for name in ("metrics.json", "replay.json", "run.rrd"):
        (staging / name).write_text(name)
    real_move = shutil.move
    seen: list[list[str]] = []

    def move_and_signal(src: Path, dst: Path) -> object:
        if not seen:
            signal.raise_signal(signal.SIGINT)
        return real_move(src, dst)

    def handler(signum: int, _frame: object) -> None:
        seen.append(sorted(p.name for p in out.iterdir()))

    monkeypatch.setattr(shutil, "move", move_and_signal)
    previous = signal.signal(signal.SIGINT, handler)
    try:
        publish(staging, out)
    finally:
        signal.signal(signal.SIGINT, previous)
    assert seen == [["metrics.json", "replay.json", "run.rrd"]]
