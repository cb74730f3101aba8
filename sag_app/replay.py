"""Re-simulate a recorded run from its ``replay.json`` and verify the state hash."""

from __future__ import annotations

import json
import logging
import tempfile
from pathlib import Path
from typing import Any

from sag_app.app import ExtraHandler, RunOptions, replay_record, run_scenario
from sag_app.config import build
from sag_app.errors import ConfigError
from sag_app.scenario import Scenario

_log = logging.getLogger(__name__)


def load_recorded(run_dir: Path) -> tuple[Scenario, dict[str, Any], list[str]]:
    """The scenario, metrics and overrides a run recorded (warns about changed versions)."""
    try:
        replay = json.loads((run_dir / "replay.json").read_text())
        metrics = json.loads((run_dir / "metrics.json").read_text())
    except FileNotFoundError as exc:
        raise ConfigError(f"{run_dir}: not a run directory ({exc.filename} missing)") from None
    except json.JSONDecodeError as exc:
        raise ConfigError(f"{run_dir}: corrupt run file: {exc}") from None
    if not isinstance(replay, dict) or not isinstance(replay.get("scenario"), dict):
        raise ConfigError(f"{run_dir / 'replay.json'}: no 'scenario' table")
    if not isinstance(metrics, dict) or "state_hash" not in metrics:
        raise ConfigError(f"{run_dir / 'metrics.json'}: no 'state_hash'")
    if metrics.get("interrupted"):
        raise ConfigError(f"{run_dir}: the run was interrupted; only complete runs can replay")
    scenario = build(Scenario, replay["scenario"], str(run_dir / "replay.json"), "scenario")
    if scenario.sim.realtime:
        _log.warning("%s ran in realtime mode: its tree was not lockstep, the hash may differ",
                     run_dir)  # fmt: skip
    now = replay_record(scenario, [])["versions"]
    for name, then in dict(replay.get("versions", {})).items():
        if now.get(name) != then:
            _log.warning(
                "%s was %s when recorded, is %s now: the hash may differ", name, then, now.get(name)
            )
    return scenario, metrics, list(replay.get("overrides", []))


def replay_run(
    run_dir: Path,
    out_dir: Path | None = None,
    *,
    record: bool = False,
    extras: tuple[ExtraHandler, ...] = (),
) -> tuple[bool, dict[str, Any], str]:
    """Re-run ``run_dir``; return (hash identical, new metrics, recorded hash).

    ``extras`` adds outputs (e.g. the video) to the re-run; they do not change the trajectory.
    """
    scenario, recorded, overrides = load_recorded(run_dir)
    out = out_dir or Path(tempfile.mkdtemp(prefix="sag-replay-"))
    options = RunOptions(out, record=record, overrides=tuple(overrides), extra_handlers=extras)
    metrics = run_scenario(scenario, options)
    expected = str(recorded.get("state_hash"))
    return metrics["state_hash"] == expected, metrics, expected
