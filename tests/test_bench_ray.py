"""The Ray executor gives the process pool's per-run state hashes (a small local Ray)."""

from __future__ import annotations

import importlib.util
import json
import os
import shutil
import signal
import socket
import subprocess
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from sag_app.cli import main

BENCH = ["bench", "settle", "--runs", "4", "--jobs", "2", "--duration", "0.3"]
BENCH += ["--set", "camera.enabled=false", "--vary", "world.init_joint_noise=0.0:0.05"]

HAS_RAY = importlib.util.find_spec("ray") is not None


def _hashes(out: Path) -> dict[int, str]:
    rows = json.loads((out / "bench.json").read_text())["runs"]
    return {row["run"]: row["state_hash"] for row in rows}


@pytest.mark.skipif(not HAS_RAY, reason="Ray is an optional extra: pip install -e '.[ray]'")
def test_ray_and_the_process_pool_give_the_same_hashes(tmp_path: Path) -> None:
    assert main([*BENCH, "--out", str(tmp_path / "pool")]) == 0
    assert main([*BENCH, "--out", str(tmp_path / "ray"), "--executor", "ray"]) == 0
    pool, ray = _hashes(tmp_path / "pool"), _hashes(tmp_path / "ray")
    assert sorted(ray) == [0, 1, 2, 3] and len(set(ray.values())) == 4
    assert ray == pool


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def _wait_for_port(port: int, timeout_s: float) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        with socket.socket() as sock:
            if sock.connect_ex(("127.0.0.1", port)) == 0:
                return
        time.sleep(0.5)
    raise TimeoutError(f"no Ray head on port {port} after {timeout_s} s")


@pytest.fixture
def ray_head(tmp_path: Path) -> Iterator[str]:
    """A one-node Ray cluster on the loopback interface, started with ``ray start --head``."""
    ray_cli = shutil.which("ray")
    if ray_cli is None:
        pytest.skip("Ray is an optional extra: pip install -e '.[ray]'")
    port = _free_port()
    env = {**os.environ, "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0"}
    argv = [ray_cli, "start", "--head", "--block", f"--port={port}", "--num-cpus=2"]
    argv += ["--include-dashboard=false", "--node-ip-address=127.0.0.1", "--disable-usage-stats"]
    log = (tmp_path / "ray_head.log").open("w")
    head = subprocess.Popen(argv, env=env, start_new_session=True, stdout=log, stderr=log)
    try:
        _wait_for_port(port, 90.0)
        yield f"127.0.0.1:{port}"
    finally:
        os.killpg(head.pid, signal.SIGKILL)  # the head and the processes it started
        head.wait()
        log.close()


@pytest.mark.skipif(not HAS_RAY, reason="Ray is an optional extra: pip install -e '.[ray]'")
def test_bench_on_a_ray_cluster_given_by_address(tmp_path: Path, ray_head: str) -> None:
    small = [*BENCH, "--runs", "2"]
    assert main([*small, "--out", str(tmp_path / "pool")]) == 0
    args = ["--executor", "ray", "--address", ray_head, "--out", str(tmp_path / "cluster")]
    assert main([*small, *args]) == 0
    assert _hashes(tmp_path / "cluster") == _hashes(tmp_path / "pool")


def test_missing_ray_is_a_clear_error(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setitem(__import__("sys").modules, "ray", None)  # import ray -> ImportError
    assert main([*BENCH, "--out", str(tmp_path / "b"), "--executor", "ray"]) == 2
    assert "pip install -e '.[ray]'" in capsys.readouterr().err
    assert not (tmp_path / "b").exists()  # refused before anything is written


def test_an_address_needs_ray(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main([*BENCH, "--out", str(tmp_path / "b"), "--address", "10.0.0.1:6379"]) == 2
    assert "--address needs --executor ray" in capsys.readouterr().err
    assert not (tmp_path / "b").exists()
