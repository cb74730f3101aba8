"""Scenarios: ``scenarios/<name>.toml`` parsed into one frozen, validated :class:`Scenario`.

A scenario names a *task* (what drives the robot and what counts as success), the world (props,
people), timed disturbances and the parameters of every layer. Every key has a default, a type
and a range; an unknown key, a wrong type or an out-of-range value is a
:class:`~sag_app.errors.ConfigError` naming the file and the dotted key (exit code 2 on the CLI).
"""

from __future__ import annotations

import enum
import functools
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any
from xml.etree import ElementTree

from sag_app.config import apply_overrides, build, load_toml, param
from sag_app.control.arm_params import ArmParams
from sag_app.control.locomotion_params import LocomotionParams
from sag_app.errors import ConfigError
from sag_app.mission.params import MissionParams
from sag_app.resources import data_dir

SCENARIO_DIR = data_dir("scenarios")
#: a scenario name: it names the default output directory runs/<name>, so no path in it
SCENARIO_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_-]{0,63}")
#: a person's name: it prefixes MuJoCo element names (<name>, <name>_hand, <name>_grip)
PERSON_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]{0,31}")
#: MuJoCo model files whose element names a person's must not shadow (person.xml is renamed)
_NAMED_MODEL_FILES = ("robot.xml", "scene.xml", "props/bottle.xml", "props/stool.xml")
_PROP_NAMES = ("world", "stool2")  # names the world builder itself uses


@functools.cache
def model_element_names() -> frozenset[str]:
    """Every ``name`` attribute of the robot, scene and prop files (our own trusted MJCF)."""
    names: set[str] = set(_PROP_NAMES)
    for rel in _NAMED_MODEL_FILES:
        root = ElementTree.parse(data_dir("models") / rel).getroot()
        names.update(e.attrib["name"] for e in root.iter() if "name" in e.attrib)
    return frozenset(names)


def name_collision(name: str, others: Iterable[str]) -> str | None:
    """The first of ``others`` that ``name``'s elements would clash with (equal or ``name_…``)."""
    return next((o for o in sorted(others) if o == name or o.startswith(f"{name}_")), None)


class Task(enum.Enum):
    """What drives the robot in a scenario."""

    SETTLE = "settle"  # joint posture springs only: the robot settles onto the floor
    LOCOMOTION = "locomotion"  # base follows a schedule of references, arm holds or swings
    MISSION = "mission"  # the behaviour tree runs Search-Approach-Grasp
    SERVO = "servo"  # IBVS on a target while trotting and being pushed (paper IV-A)


@dataclass(frozen=True)
class SimParams:
    """Clock and pacing."""

    duration_s: float = param(5.0, lo=0.001, hi=3600.0, doc="simulated time [s]")
    timestep_s: float = param(0.001, lo=1e-4, hi=0.005, doc="physics step [s]")
    realtime: bool = param(False, doc="pace to the wall clock instead of lockstep")
    tree_period_s: float = param(0.02, lo=0.001, hi=1.0, doc="behaviour-tree tick period [s]")

    def __post_init__(self) -> None:
        ratio = self.tree_period_s / self.timestep_s
        if abs(ratio - round(ratio)) > 1e-9:
            raise ConfigError("tree_period_s must be an integer multiple of timestep_s")


class VisionWorkerKind(enum.Enum):
    """Where camera frames are rendered and detected."""

    PROCESS = "process"  # a worker process: another core (the default)
    INLINE = "inline"  # the sim thread itself (same results, no second core)


@dataclass(frozen=True)
class CameraParams:
    """Eye-in-hand RGB-D rendering and detection.

    Frame k is rendered from the state at ``t_k`` and its detection reaches the controller and
    the tree at ``t_k + latency_frames / rate_hz`` (a D435i colour pipeline delivers about one
    frame period late); the sim waits for it if the worker is slower, so results never depend
    on the machine's speed.
    """

    enabled: bool = param(True)
    rate_hz: float = param(30.0, lo=1.0, hi=120.0, doc="render rate [Hz]")
    # at most the off-screen buffer of models/scene.xml (<visual><global offwidth offheight>)
    width: int = param(640, lo=32, hi=1280, doc="[px], at most the off-screen buffer's width")
    height: int = param(480, lo=24, hi=960, doc="[px], at most the off-screen buffer's height")
    latency_frames: float = param(
        1.0, lo=0.0, hi=10.0, doc="detection delivery latency [frame periods]"
    )
    worker: VisionWorkerKind = param(VisionWorkerKind.PROCESS)
    roi_render: bool = param(
        True,
        doc="render only the detection's region of interest when it settles the detection "
        "(the same detections, bit for bit; false renders every frame whole)",
    )


@dataclass(frozen=True)
class RecordParams:
    """What a run writes besides metrics.json."""

    enabled: bool = param(True, doc="write run.rrd")
    state_rate_hz: float = param(
        100.0, lo=1.0, hi=1000.0, doc="body poses and scalars logging rate [Hz]"
    )
    marker_rate_hz: float = param(
        30.0, lo=1.0, hi=1000.0, doc="foot contacts, GRF arrows, wrist points logging rate [Hz]"
    )
    camera_rate_hz: float = param(5.0, lo=0.1, hi=30.0, doc="camera logging rate [Hz]")
    jpeg_quality: int = param(70, lo=10, hi=100)


@dataclass(frozen=True)
class ForceWindow:
    """An external wrench on a named body over a time window (a push)."""

    body: str = param("trunk", doc="MuJoCo body name")
    t_start_s: float = param(0.0, lo=0.0, doc="[s]")
    duration_s: float = param(0.2, lo=0.0, doc="[s]")
    force_n: tuple[float, float, float] = param((0.0, 0.0, 0.0), lo=-5000.0, hi=5000.0)
    torque_nm: tuple[float, float, float] = param((0.0, 0.0, 0.0), lo=-1000.0, hi=1000.0)
    frame: str = param("world", doc="'world' or 'base' (force axes of the trunk yaw frame)")

    def __post_init__(self) -> None:
        if self.frame not in ("world", "base"):
            raise ConfigError(f"frame {self.frame!r} is not one of ['world', 'base']")


@dataclass(frozen=True)
class BottleParams:
    """The blue 0.5 L bottle (a free body)."""

    enabled: bool = param(True)
    pos: tuple[float, float, float] = param((2.0, 0.0, 0.0), lo=-50.0, hi=50.0, doc="[m]")
    on_stool: bool = param(True, doc="stand it on the stool (pos z is then ignored)")
    held_by: str | None = param(None, doc="name of the person holding it at the start")


@dataclass(frozen=True)
class PersonParams:
    """A person stand-in (static torso) with a mocap hand that may hold the bottle by weld."""

    name: str = param("alice", doc="unique name; bodies are '<name>' and '<name>_hand'")
    pos: tuple[float, float] = param((2.5, 1.0), lo=-50.0, hi=50.0, doc="feet x, y [m]")
    hand: tuple[float, float, float] = param((2.3, 0.9, 1.1), lo=-50.0, hi=50.0, doc="[m]")

    def __post_init__(self) -> None:
        if not PERSON_NAME.fullmatch(self.name):
            raise ConfigError(
                f"name {self.name!r}: a person's name is a letter, then letters, digits or _"
            )
        clash = name_collision(self.name, model_element_names())
        if clash is not None:
            raise ConfigError(f"name {self.name!r} collides with the model's element {clash!r}")


@dataclass(frozen=True)
class ThrowParams:
    """The holder throws the bottle to another person, who catches it near the hand."""

    enabled: bool = param(False)
    t_s: float = param(6.0, lo=0.0, doc="release time [s]")
    to: str = param("bob", doc="name of the catcher")
    flight_s: float = param(0.75, lo=0.2, hi=2.0, doc="ballistic flight time [s]")
    catch_radius_m: float = param(0.12, lo=0.01, hi=0.5, doc="catch when this close [m]")


@dataclass(frozen=True)
class HandoverParams:
    """The holder lets go once both gripper pads have squeezed the bottle for a while."""

    enabled: bool = param(True)
    squeeze_s: float = param(0.3, lo=0.0, hi=5.0, doc="both pads in contact this long [s]")


@dataclass(frozen=True)
class StoolParams:
    """A static stool."""

    enabled: bool = param(True)
    pos: tuple[float, float] = param((2.0, 0.0), lo=-50.0, hi=50.0, doc="x, y [m]")
    height: float = param(0.55, lo=0.3, hi=0.9, doc="seat height [m]")


@dataclass(frozen=True)
class RelocateParams:
    """A person takes the bottle from its stool, hides it behind their back, then puts it on the
    second stool (``world.second_stool``).

    It starts when the robot's base comes within ``trigger_distance_m`` (horizontal) of the
    bottle. The person's mocap hand moves in straight lines at ``hand_speed_mps``: to the
    bottle, which it then holds by weld, 0.15 m up, along the hand waypoints ``path`` (the last
    one is the hiding place), waits ``hide_s``, back along ``path`` reversed, over the second
    stool and down until the bottle stands on it; it lets go and moves up.
    """

    enabled: bool = param(False)
    by: str = param("carol", doc="name of the person")
    trigger_distance_m: float = param(1.6, lo=0.3, hi=10.0, doc="robot-bottle distance [m]")
    path: tuple[tuple[float, float, float], ...] = param(
        ((3.0, 0.0, 1.0),), lo=-50.0, hi=50.0, doc="hand waypoints to the hiding place [m]"
    )
    hide_s: float = param(4.0, lo=0.0, hi=60.0, doc="time the bottle stays hidden [s]")
    hand_speed_mps: float = param(0.6, lo=0.05, hi=3.0, doc="hand speed [m/s]")

    def __post_init__(self) -> None:
        if not self.path:
            raise ConfigError("relocate.path needs at least one waypoint (the hiding place)")


@dataclass(frozen=True)
class WorldParams:
    """Props placed in the scene around the robot (robot starts at the origin facing +x)."""

    robot_yaw: float = param(0.0, lo=-3.1416, hi=3.1416, doc="initial heading [rad]")
    init_joint_noise: float = param(0.0, lo=0.0, hi=0.2, doc="random initial joint offsets [rad]")
    floor_friction: float = param(1.0, lo=0.05, hi=3.0)
    bottle: BottleParams = param(BottleParams())
    stool: StoolParams = param(StoolParams())
    second_stool: StoolParams = param(StoolParams(enabled=False), doc="where a relocation puts it")
    people: tuple[PersonParams, ...] = param(())
    throw: ThrowParams = param(ThrowParams())
    handover: HandoverParams = param(HandoverParams())
    relocate: RelocateParams = param(RelocateParams())

    def __post_init__(self) -> None:
        names = [p.name for p in self.people]
        for i, name in enumerate(names):
            clash = name_collision(name, names[:i] + names[i + 1 :])
            if clash is not None:
                raise ConfigError(f"people: names {name!r} and {clash!r} collide")
        held = self.bottle.held_by
        if held is not None and held not in names:
            raise ConfigError(f"bottle.held_by {held!r} is not one of the people {names}")
        if self.throw.enabled and (held is None or self.throw.to not in names):
            raise ConfigError("throw needs bottle.held_by and throw.to naming people")
        if self.relocate.enabled:
            if self.relocate.by not in names:
                raise ConfigError(
                    f"relocate.by {self.relocate.by!r} is not one of the people {names}"
                )
            if not (self.second_stool.enabled and self.stool.enabled and self.bottle.on_stool):
                raise ConfigError("relocate needs the bottle on the stool and second_stool enabled")
            if held is not None or self.throw.enabled:
                raise ConfigError("relocate cannot be combined with bottle.held_by or throw")


@dataclass(frozen=True)
class SettleParams:
    """Joint posture springs of the settle task (kp = 0: damping only)."""

    kp: float = param(300.0, lo=0.0, hi=5000.0, doc="posture stiffness [N m/rad]")
    damping: float = param(20.0, lo=0.0, hi=1000.0, doc="joint damping [N m s/rad]")


@dataclass(frozen=True)
class BaseSegment:
    """From ``t_s`` on, the base reference is this (locomotion scenarios)."""

    t_s: float = param(0.0, lo=0.0, doc="start time of the entry [s]")
    gait: str = param("stand", doc="'stand' or 'trot'")
    v_forward: float = param(0.0, lo=-1.5, hi=1.5, doc="[m/s]")
    v_lateral: float = param(0.0, lo=-1.0, hi=1.0, doc="[m/s]")
    yaw_rate: float = param(0.0, lo=-2.0, hi=2.0, doc="[rad/s]")
    heading: float | None = param(None, lo=-7.0, hi=7.0, doc="absolute yaw target [rad]")
    height: float | None = param(None, lo=0.3, hi=0.7, doc="base height; none = home [m]")
    pitch: float = param(0.0, lo=-0.5, hi=0.5, doc="base pitch, + nose down [rad]")

    def __post_init__(self) -> None:
        if self.gait not in ("stand", "trot"):
            raise ConfigError(f"gait {self.gait!r} is not one of ['stand', 'trot']")


@dataclass(frozen=True)
class ArmMotionParams:
    """Arm joint posture hold around home, plus an optional scripted sinusoid (locomotion)."""

    kp: float = param(60.0, lo=0.0, hi=2000.0, doc="joint stiffness [N m/rad]")
    kd: float = param(6.0, lo=0.0, hi=200.0, doc="joint damping [N m s/rad]")
    t_start_s: float = param(1e9, lo=0.0, doc="start of the sinusoid [s] (default never)")
    frequency_hz: float = param(0.25, lo=0.0, hi=5.0, doc="[Hz]")
    amplitude_rad: tuple[float, float, float, float, float, float, float] = param(
        (0.0,) * 7, lo=-3.0, hi=3.0, doc="per joint J1..J7 [rad]"
    )


@dataclass(frozen=True)
class ServoWalkParams:
    """Servo task: walk towards the object while servoing on it (paper IV-A, walking).

    From ``start_s`` on the base trots forward with its heading following the camera's optical
    axis (the wrist as a helm, Sec. III-B) until the object is ``stop_distance_m`` from the
    shoulder, then trots in place. With ``look_ahead_m`` > 0 the camera first looks at the point
    that far ahead of the initial base pose, ``look_height_m`` above the ground (the look-at law
    of the search), until the object is first detected; the IBVS takes over from there.
    """

    enabled: bool = param(False, doc="walk towards the object")
    look_ahead_m: float = param(0.0, lo=0.0, hi=10.0, doc="look this far ahead first; 0 = off [m]")
    look_height_m: float = param(0.6, lo=0.0, hi=2.0, doc="height of the look-ahead point [m]")
    start_s: float = param(2.0, lo=0.0, doc="start of the walk [s]")
    speed_mps: float = param(0.25, lo=0.05, hi=0.8, doc="forward speed [m/s]")
    stop_distance_m: float = param(0.9, lo=0.4, hi=3.0, doc="shoulder-object stop distance [m]")


@dataclass(frozen=True)
class LocomotionGoals:
    """Windows and thresholds of the locomotion metrics; ``success`` = all thresholds hold."""

    settle_s: float = param(1.0, lo=0.0, doc="ignore the start for height/attitude [s]")
    window_s: tuple[float, float] = param((0.0, 1e9), lo=0.0, doc="velocity window [s]")
    height_m: float | None = param(None, lo=0.3, hi=0.7, doc="commanded height; none = home")
    final_heading_deg: float | None = param(None, lo=-360.0, hi=360.0, doc="yaw target [deg]")
    max_height_rms_err_m: float = param(0.01, lo=0.0)
    max_roll_pitch_deg: float = param(3.0, lo=0.0)
    max_xy_drift_m: float = param(1e9, lo=0.0)
    max_vel_err_ratio: float = param(0.1, lo=0.0)
    max_yaw_err_deg: float = param(5.0, lo=0.0)


@dataclass(frozen=True)
class Scenario:
    """One scenario, as loaded from its TOML file (+ CLI overrides)."""

    name: str = param("unnamed")
    description: str = param("")
    task: Task = param(Task.SETTLE)
    seed: int = param(0, lo=0, hi=2**32 - 1)
    sim: SimParams = param(SimParams())
    camera: CameraParams = param(CameraParams())
    record: RecordParams = param(RecordParams())
    world: WorldParams = param(WorldParams())
    disturbances: tuple[ForceWindow, ...] = param(())
    settle: SettleParams = param(SettleParams())
    locomotion: LocomotionParams = param(LocomotionParams())
    base_schedule: tuple[BaseSegment, ...] = param(())
    arm_motion: ArmMotionParams = param(ArmMotionParams())
    goals: LocomotionGoals = param(LocomotionGoals())
    servo_walk: ServoWalkParams = param(ServoWalkParams())
    mission: MissionParams = param(MissionParams())
    arm: ArmParams = param(ArmParams())

    def __post_init__(self) -> None:
        if not SCENARIO_NAME.fullmatch(self.name):
            raise ConfigError(
                f"name {self.name!r}: a scenario name is letters, digits, _ and - (at most 64; "
                "it names the output directory, so it is not a path)"
            )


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


def load_scenario(name_or_path: str, overrides: Sequence[str] = ()) -> Scenario:
    """Load (resolving ``extends``), override (``dotted.key=value``) and validate a scenario."""
    path = resolve_path(name_or_path)
    data = load_scenario_data(path)
    data.setdefault("name", path.stem)
    source = str(path) if not overrides else f"{path} (with --set {' '.join(overrides)})"
    return build(Scenario, apply_overrides(data, overrides), source)
