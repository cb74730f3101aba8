"""The vision worker process fails fast, with a clear error, when it cannot start."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

SCRIPT = textwrap.dedent(
    """
    from sag_app.sim.world import WorldParams, build_world
    from sag_app.vision.worker import ProcessWorker, VisionSetup

    # no `if __name__ == "__main__":` guard: the spawned worker re-runs this module and dies
    worker = ProcessWorker(build_world(WorldParams(), 0.001), VisionSetup(64, 48))
    worker.close()
    """
)


def test_a_worker_that_dies_while_starting_is_an_error_not_a_hang(tmp_path: Path) -> None:
    script = tmp_path / "no_main_guard.py"
    script.write_text(SCRIPT)
    # before the fix the parent blocked for ever writing the model into the dead child's pipe
    proc = subprocess.run(
        [sys.executable, str(script)], capture_output=True, text=True, timeout=120, cwd=tmp_path
    )
    assert proc.returncode != 0
    assert "vision worker process died while starting" in proc.stderr
    assert '__name__ == "__main__"' in proc.stderr
