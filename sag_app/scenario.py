"""Scenarios: ``scenarios/<name>.toml`` parsed into one frozen, validated :class:`Scenario`.

A scenario names a *task* (what drives the robot and what counts as success), the world (props,
people), timed disturbances and the parameters of every layer. Every key has a default, a type
and a range; an unknown key, a wrong type or an out-of-range value is a
:class:`~sag_app.errors.ConfigError` naming the file and the dotted key (exit code 2 on the CLI).
"""

from __future__ import annotations

import enum
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sag_app.config import apply_overrides, build, load_toml, param
from sag_app.control.arm_params import ArmParams
from sag_app.control.locomotion_params import LocomotionParams
from sag_app.errors import ConfigError
from sag_app.mission.params import MissionParams
from sag_app.profiles import Profile, profile_table
from sag_app.resources import data_dir
from sag_app.sensing.params import SensingParams
from sag_app.sim.fault_params import FaultSpec
from sag_app.sim.object_params import TargetParams
from sag_app.sim.objects import target_problem
from sag_app.sim.params import (
    ActuatorParams,
    CameraParams,
    ForceWindow,
    RecordParams,
    SimParams,
    WorldParams,
)
from sag_app.tasks.params import (
    ArmMotionParams,
    BaseSegment,
    LocomotionGoals,
    ServoWalkParams,
    SettleParams,
)

SCENARIO_DIR = data_dir("scenarios")
#: a scenario name: it names the default output directory runs/<name>, so no path in it
SCENARIO_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_-]{0,63}")


class Task(enum.Enum):
    """What drives the robot in a scenario."""

    SETTLE = "settle"  # joint posture springs only: the robot settles onto the floor
    LOCOMOTION = "locomotion"  # base follows a schedule of references, arm holds or swings
    MISSION = "mission"  # the behaviour tree runs Search-Approach-Grasp
    SERVO = "servo"  # IBVS on a target while trotting and being pushed (paper IV-A)


@dataclass(frozen=True)
class Scenario:
    """One scenario, as loaded from its TOML file (+ CLI overrides)."""

    name: str = param("unnamed")
    description: str = param("")
    task: Task = param(Task.SETTLE)
    seed: int = param(0, lo=0, hi=2**32 - 1)
    profile: Profile = param(Profile.SAG, doc="named configuration under the tables (profiles.py)")
    sim: SimParams = param(SimParams())
    camera: CameraParams = param(CameraParams())
    record: RecordParams = param(RecordParams())
    target: TargetParams = param(
        TargetParams(), doc="what the robot looks for: a kind and a colour (world.bottle is blue)"
    )
    world: WorldParams = param(WorldParams())
    disturbances: tuple[ForceWindow, ...] = param(())
    faults: tuple[FaultSpec, ...] = param(())
    settle: SettleParams = param(SettleParams())
    locomotion: LocomotionParams = param(LocomotionParams())
    base_schedule: tuple[BaseSegment, ...] = param(())
    arm_motion: ArmMotionParams = param(ArmMotionParams())
    goals: LocomotionGoals = param(LocomotionGoals())
    servo_walk: ServoWalkParams = param(ServoWalkParams())
    mission: MissionParams = param(MissionParams())
    arm: ArmParams = param(ArmParams())
    sensing: SensingParams = param(SensingParams())
    actuators: ActuatorParams = param(ActuatorParams())

    def __post_init__(self) -> None:
        if not SCENARIO_NAME.fullmatch(self.name):
            raise ConfigError(
                f"name {self.name!r}: a scenario name is letters, digits, _ and - (at most 64; "
                "it names the output directory, so it is not a path)"
            )
        problem = target_problem(self.world, self.target)
        if problem is not None:
            raise ConfigError(problem)


def scenario_names(directory: Path = SCENARIO_DIR) -> list[str]:
    """Names of the scenarios shipped in ``scenarios/``."""
    return sorted(p.stem for p in directory.glob("*.toml"))


def resolve_path(name_or_path: str, directory: Path = SCENARIO_DIR) -> Path:
    """A scenario name from ``scenarios/`` or a path to a TOML file."""
    path = Path(name_or_path)
    if path.suffix == ".toml" or path.exists():
        if not path.is_file():
            raise ConfigError(f"{path}: no such scenario file")
        return path
    candidate = directory / f"{name_or_path}.toml"
    if candidate.is_file():
        return candidate
    valid = ", ".join(scenario_names(directory)) or "(none)"
    raise ConfigError(f"unknown scenario '{name_or_path}'; valid names: {valid}")


#: how many ``extends`` links a scenario may follow (a longer chain is surely a mistake)
MAX_EXTENDS = 8


def merge_tables(base: Mapping[str, Any], top: Mapping[str, Any]) -> dict[str, Any]:
    """``top`` over ``base``: tables merge key by key, everything else (numbers, strings,
    arrays, arrays of tables such as ``disturbances``) is replaced whole."""
    out = dict(base)
    for key, value in top.items():
        below = out.get(key)
        if isinstance(value, dict) and isinstance(below, dict):
            out[key] = merge_tables(below, value)
        else:
            out[key] = value
    return out


def load_scenario_data(path: Path) -> dict[str, Any]:
    """A scenario file's table with its ``extends`` chain resolved.

    ``extends = "NAME"`` (a scenario beside this file, or a path to a TOML file) starts
    from that scenario's table and lays this file's keys over it (:func:`merge_tables`); the
    base's ``description`` and ``name`` are not inherited. A missing base, a cycle or a chain
    longer than :data:`MAX_EXTENDS` is a :class:`ConfigError` naming the file.
    """
    chain: list[Path] = []
    data = load_toml(path)
    layers = [data]
    while "extends" in data:
        base_name = data["extends"]
        if not isinstance(base_name, str):
            raise ConfigError(f"{path}: key 'extends': expected a scenario name, got {base_name!r}")
        chain.append(path.resolve())
        try:
            path = resolve_path(base_name, path.parent)
        except ConfigError as exc:
            raise ConfigError(f"{chain[-1]}: key 'extends': {exc}") from None
        if path.resolve() in chain or len(chain) > MAX_EXTENDS:
            raise ConfigError(f"{chain[0]}: key 'extends': a cycle or a chain over {MAX_EXTENDS}")
        data = load_toml(path)
        layers.append({k: v for k, v in data.items() if k not in ("name", "description")})
    merged: dict[str, Any] = {}
    for layer in reversed(layers):
        merged = merge_tables(merged, layer)
    merged.pop("extends", None)
    return merged


def with_profile(data: Mapping[str, Any], source: str) -> dict[str, Any]:
    """``data`` laid over the tables of the profile it names (``profile``, default ``sag``).

    Raises:
        ConfigError: an unknown profile, naming ``source`` and the valid ones.
    """
    name = data.get("profile", Profile.SAG.value)
    valid = [p.value for p in Profile]
    if name not in valid:
        raise ConfigError(f"{source}: key 'profile': {name!r} is not one of {valid}")
    return merge_tables(profile_table(Profile(name)), data)


def load_scenario(name_or_path: str, overrides: Sequence[str] = ()) -> Scenario:
    """Load (resolving ``extends``), override (``dotted.key=value``) and validate a scenario.

    The order, last wins: the profile's tables (:mod:`sag_app.profiles`), the scenario file
    (with its ``extends`` chain), the overrides.
    """
    path = resolve_path(name_or_path)
    data = load_scenario_data(path)
    data.setdefault("name", path.stem)
    source = str(path) if not overrides else f"{path} (with --set {' '.join(overrides)})"
    return build(Scenario, with_profile(apply_overrides(data, overrides), source), source)
