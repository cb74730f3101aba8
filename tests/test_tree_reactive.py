"""Tick-by-tick behaviour of loaded trees with scripted stub leaves (py_trees test style).

Every test asserts the status of every node after every tick, INVALID included for nodes that
were pre-empted or never reached, and, where order matters, the journal of leaf calls.
"""

from __future__ import annotations

import enum
import typing
from pathlib import Path

import py_trees
import pytest
from py_trees.common import Status

from sag_app.control.references import BaseReference, GaitMode, GripperReference, References
from sag_app.mission.reference_owner import OwnershipError, ReferenceOwner, ReferencePart
from sag_app.tree.clock import ClockError, ManualClock
from sag_app.tree.loader import load_tree, load_tree_string
from sag_app.tree.ports import BlackboardRef, Port, PortDirection
from sag_app.tree.registry import LeafKind, Registry
from sag_app.tree.scripted import (
    Event,
    FlagCondition,
    Journal,
    ScriptedLeaf,
    scripted_registry,
)
from sag_app.tree.ticker import TreeTicker

S, F, R, INV = Status.SUCCESS, Status.FAILURE, Status.RUNNING, Status.INVALID
TICK_S = 0.02  # the tree ticks every 20 ms of simulation time
BASE = ReferencePart.BASE
LETTER = {"S": S, "F": F, "R": R}


class Drive(py_trees.behaviour.Behaviour):
    """Stub action driving the base forward; when halted it stops it (careful: if it owns it)."""

    def __init__(self, name: str, v_forward: float, careful: bool = True) -> None:
        super().__init__(name=name)
        self.v_forward = v_forward
        self.careful = careful
        self.owner = ReferenceOwner(name)

    def setup(self, **kwargs: typing.Any) -> None:
        self.owner.bind(kwargs["refs"])

    def _command(self) -> BaseReference:
        return BaseReference(gait=GaitMode.TROT, v_forward=self.v_forward)

    def initialise(self) -> None:
        self.owner.write(BASE, self._command())

    def update(self) -> Status:
        self.owner.write(BASE, self._command())
        return Status.RUNNING

    def terminate(self, new_status: Status) -> None:
        if new_status != Status.INVALID:
            return
        if self.careful:
            self.owner.release(BASE, fallback=BaseReference())
        else:
            self.owner.refs.base = BaseReference()


def _registry() -> Registry:
    registry = scripted_registry()
    registry.register(
        "Drive", Drive, (Port("v_forward", float, low=0.0), Port("careful", bool, True))
    )
    return registry


class Harness:
    """A loaded tree, its sim clock, references and journal; ``tick()`` returns all statuses."""

    def __init__(self, body: str, *, with_clock: bool = True) -> None:
        text = f'<root BTCPP_format="4"><BehaviorTree ID="T">{body}</BehaviorTree></root>'
        self.root = load_tree_string(text, _registry())
        self.clock = ManualClock()
        self.refs = References()
        self.journal: Journal = []
        self.tree = py_trees.trees.BehaviourTree(self.root)
        handles: dict[str, typing.Any] = {"journal": self.journal, "refs": self.refs}
        if with_clock:
            handles["clock"] = self.clock
        self.tree.setup(**handles)
        self.nodes = {node.name: node for node in self.root.iterate()}
        assert len(self.nodes) == len(list(self.root.iterate())), "test node names must be unique"

    def tick(self) -> dict[str, Status]:
        """One tree tick at the current sim time, then advance 20 ms."""
        self.journal.clear()
        self.tree.tick()
        self.clock.advance(TICK_S)
        return {name: node.status for name, node in self.nodes.items()}

    def events(self) -> list[tuple[str, str]]:
        """The journal of the last tick as (leaf, call) pairs."""
        return [(event.leaf, event.what) for event in self.journal]


@pytest.fixture(autouse=True)
def _clean_blackboard() -> typing.Iterator[None]:
    py_trees.blackboard.Blackboard.clear()
    yield
    py_trees.blackboard.Blackboard.clear()


def _set_flag(key: str, value: bool) -> None:
    py_trees.blackboard.Blackboard.set(key, value)


# --- composites ----------------------------------------------------------------------------------


def test_sequence_with_memory_does_not_retick_finished_children() -> None:
    h = Harness(
        '<Sequence name="seq"><Scripted name="a" script="S"/>'
        '<Scripted name="b" script="R,R,S"/></Sequence>'
    )
    assert h.tick() == {"seq": R, "a": S, "b": R}
    assert h.tick() == {"seq": R, "a": S, "b": R}
    assert ("a", "update") not in h.events()
    assert h.tick() == {"seq": S, "a": S, "b": S}
    assert h.tick() == {"seq": S, "a": S, "b": S}  # restarts from the first child
    assert h.events()[:4] == [
        ("a", "terminate"),  # re-entry first resets the finished children (to INVALID)
        ("b", "terminate"),
        ("a", "initialise"),
        ("a", "update"),
    ]


def test_reactive_sequence_reticks_its_condition_and_halts_the_action_on_failure() -> None:
    h = Harness(
        '<ReactiveSequence name="rs"><Flag name="visible" flag="{visible}"/>'
        '<Scripted name="track" script="R" then="R"/></ReactiveSequence>'
    )
    _set_flag("/visible", True)
    assert h.tick() == {"rs": R, "visible": S, "track": R}
    assert h.tick() == {"rs": R, "visible": S, "track": R}
    assert h.events() == [("track", "update")]  # not re-initialised
    _set_flag("/visible", False)
    assert h.tick() == {"rs": F, "visible": F, "track": INV}
    assert h.journal == [Event("track", "terminate", INV)]
    _set_flag("/visible", True)
    assert h.tick() == {"rs": R, "visible": S, "track": R}
    assert h.events() == [("track", "initialise"), ("track", "update")]


def test_fallback_with_memory_resumes_the_running_child() -> None:
    h = Harness(
        '<Fallback name="fb"><Scripted name="a" script="F,S"/>'
        '<Scripted name="b" script="R,S"/></Fallback>'
    )
    assert h.tick() == {"fb": R, "a": F, "b": R}
    assert h.tick() == {"fb": S, "a": INV, "b": S}  # a is not re-ticked, only cleared
    assert ("a", "update") not in h.events()


REACTIVE_MISSION = (
    '<ReactiveFallback name="mission">'
    '<ReactiveSequence name="branch"><Flag name="visible" flag="{visible}"/>'
    '<Scripted name="approach" script="R" then="R"/></ReactiveSequence>'
    '<Scripted name="search" script="R" then="R"/>'
    "</ReactiveFallback>"
)


def test_reactive_fallback_switches_branches_both_ways() -> None:
    h = Harness(REACTIVE_MISSION)
    _set_flag("/visible", False)
    lost = {"mission": R, "branch": F, "visible": F, "approach": INV, "search": R}
    seen = {"mission": R, "branch": R, "visible": S, "approach": R, "search": INV}
    assert h.tick() == lost
    assert h.tick() == lost
    _set_flag("/visible", True)
    assert h.tick() == seen
    # the new branch runs first, the pre-empted leaf is halted afterwards, as in BT.CPP (its
    # tracker's #1031)
    assert h.events() == [
        ("approach", "initialise"),
        ("approach", "update"),
        ("search", "terminate"),
    ]
    assert h.tick() == seen
    _set_flag("/visible", False)
    assert h.tick() == lost
    # inside the failing branch the halt comes first, then the fallback starts search
    assert h.events() == [
        ("approach", "terminate"),
        ("search", "initialise"),
        ("search", "update"),
    ]


# --- parallel ------------------------------------------------------------------------------------


def test_parallel_success_count_one_halts_the_others() -> None:
    h = Harness(
        '<Parallel name="par" success_count="1" failure_count="1">'
        '<Scripted name="a" script="R,R,S"/><Scripted name="b" script="R" then="R"/></Parallel>'
    )
    assert h.tick() == {"par": R, "a": R, "b": R}
    assert h.tick() == {"par": R, "a": R, "b": R}
    assert h.tick() == {"par": S, "a": S, "b": INV}
    # decided right after a, before b's turn; then the running b is halted
    assert h.events() == [("a", "update"), ("a", "terminate"), ("b", "terminate")]


def test_parallel_default_waits_for_all_and_skips_finished_children() -> None:
    h = Harness(
        '<Parallel name="par"><Scripted name="a" script="S"/>'
        '<Scripted name="b" script="R,S"/></Parallel>'
    )
    assert h.tick() == {"par": R, "a": S, "b": R}
    assert h.tick() == {"par": S, "a": S, "b": S}
    assert h.events() == [("b", "update"), ("b", "terminate")]
    assert h.tick() == {"par": S, "a": S, "b": S}  # re-entry restarts every child
    assert ("a", "initialise") in h.events()


def test_parallel_default_fails_on_the_first_failure() -> None:
    h = Harness(
        '<Parallel name="par"><Scripted name="a" script="R" then="R"/>'
        '<Scripted name="b" script="R,F"/></Parallel>'
    )
    assert h.tick() == {"par": R, "a": R, "b": R}
    assert h.tick() == {"par": F, "a": INV, "b": F}


def test_parallel_fails_as_soon_as_success_is_impossible() -> None:
    h = Harness(
        '<Parallel name="par" success_count="2" failure_count="3">'
        '<Scripted name="a" script="F"/><Scripted name="b" script="F"/>'
        '<Scripted name="c" script="R"/></Parallel>'
    )
    assert h.tick() == {"par": F, "a": F, "b": F, "c": INV}
    assert ("c", "update") not in h.events()


def test_parallel_relative_thresholds() -> None:
    h = Harness(
        '<Parallel name="par" success_count="-2" failure_count="-1">'
        '<Scripted name="a" script="F"/><Scripted name="b" script="R,S"/>'
        '<Scripted name="c" script="R,R,S"/></Parallel>'
    )
    assert h.tick() == {"par": R, "a": F, "b": R, "c": R}  # 2 successes needed, 3 failures
    assert h.tick() == {"par": R, "a": F, "b": S, "c": R}
    assert h.tick() == {"par": S, "a": F, "b": S, "c": S}


# --- decorators ----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("tag", "script", "expected"),
    [
        ("Inverter", "R,S,F", [R, F, S]),
        ("ForceSuccess", "R,F,S", [R, S, S]),
        ("ForceFailure", "R,S,F", [R, F, F]),
    ],
)
def test_status_decorators(tag: str, script: str, expected: list[Status]) -> None:
    h = Harness(f'<{tag} name="dec"><Scripted name="leaf" script="{script}"/></{tag}>')
    for status, letter in zip(expected, script.split(","), strict=True):
        assert h.tick() == {"dec": status, "leaf": LETTER[letter]}


@pytest.mark.parametrize(
    ("attempts", "script", "expected"),
    [
        (3, "F,F,S", [R, R, S]),
        (3, "F,F,F", [R, R, F]),
        (3, "R,S", [R, S]),
        (-1, "F,F,F,F,S", [R, R, R, R, S]),
    ],
)
def test_retry_until_successful(attempts: int, script: str, expected: list[Status]) -> None:
    h = Harness(
        f'<RetryUntilSuccessful name="retry" num_attempts="{attempts}">'
        f'<Scripted name="leaf" script="{script}"/></RetryUntilSuccessful>'
    )
    for status, letter in zip(expected, script.split(","), strict=True):
        assert h.tick() == {"retry": status, "leaf": LETTER[letter]}
        if letter == "F" and status == R:
            assert h.nodes["retry"].feedback_message.endswith("retrying")


def test_retry_restarts_a_child_that_fails_after_running_in_the_same_tick() -> None:
    """BT.CPP RetryNode: a child failing after RUNNING restarts at once: success at tick 5."""
    h = Harness(
        '<RetryUntilSuccessful name="retry" num_attempts="4">'
        '<Scripted name="leaf" script="R,F,R,F,R,R,F,S"/></RetryUntilSuccessful>'
    )
    assert h.tick() == {"retry": R, "leaf": R}
    assert h.tick() == {"retry": R, "leaf": R}  # F, then restarted at once: R
    assert h.events() == [
        ("leaf", "update"),
        ("leaf", "terminate"),
        ("leaf", "initialise"),
        ("leaf", "update"),
    ]
    assert [h.tick()["retry"] for _ in range(3)] == [R, R, S]
    assert h.nodes["retry"].failures == 3


def test_retry_fails_at_once_when_the_last_attempt_fails_after_running() -> None:
    h = Harness(
        '<RetryUntilSuccessful name="retry" num_attempts="2">'
        '<Scripted name="leaf" script="R,F,R,F"/></RetryUntilSuccessful>'
    )
    assert [h.tick()["retry"] for _ in range(3)] == [R, R, F]


@pytest.mark.parametrize(
    ("cycles", "script", "expected"),
    [
        (3, "S,S,S", [R, R, S]),  # a child done in one tick: one cycle per tick
        (3, "S,F", [R, F]),
        (-1, "S,S,S,S,F", [R, R, R, R, F]),
        (2, "R,S,R,S", [R, R, S]),  # a child that succeeds after RUNNING restarts at once
    ],
)
def test_repeat(cycles: int, script: str, expected: list[Status]) -> None:
    h = Harness(
        f'<Repeat name="repeat" num_cycles="{cycles}">'
        f'<Scripted name="leaf" script="{script}"/></Repeat>'
    )
    assert [h.tick()["repeat"] for _ in expected] == expected
    if expected[-1] == S:
        assert h.nodes["repeat"].feedback_message == f"repeated {cycles} cycles"


def test_retry_restarts_the_child_after_each_failure() -> None:
    h = Harness(
        '<RetryUntilSuccessful name="retry" num_attempts="3">'
        '<Scripted name="leaf" script="F,F,S"/></RetryUntilSuccessful>'
    )
    for _ in range(3):
        h.tick()
        assert h.events()[0] == ("leaf", "initialise")


def test_timeout_halts_the_child_after_msec_of_sim_time() -> None:
    h = Harness(
        '<Timeout name="timeout" msec="100"><Scripted name="leaf" script="R" then="R"/></Timeout>'
    )
    for _ in range(5):  # t = 0, 20, 40, 60, 80 ms
        assert h.tick() == {"timeout": R, "leaf": R}
    assert h.tick() == {"timeout": F, "leaf": INV}  # t = 100 ms
    assert h.events() == [("leaf", "terminate")]
    assert h.tick() == {"timeout": R, "leaf": R}  # re-entry restarts the timer and the child
    assert h.events() == [("leaf", "initialise"), ("leaf", "update")]


def test_timeout_reflects_a_child_that_finishes_in_time() -> None:
    h = Harness('<Timeout name="timeout" msec="100"><Scripted name="leaf" script="R,F"/></Timeout>')
    assert h.tick() == {"timeout": R, "leaf": R}
    assert h.tick() == {"timeout": F, "leaf": F}
    assert h.nodes["timeout"].feedback_message == "child failure after 0.020 s"


def test_timeout_ignores_wall_time() -> None:
    h = Harness(
        '<Timeout name="timeout" msec="1"><Scripted name="leaf" script="R" then="R"/></Timeout>'
    )
    h.clock.t = 5.0
    h.tree.tick()
    h.tree.tick()  # sim time has not moved: however long the wall clock took, still running
    assert (h.nodes["timeout"].status, h.nodes["leaf"].status) == (R, R)


def test_delay_waits_before_ticking_its_child() -> None:
    h = Harness('<Delay name="delay" delay_msec="40"><Scripted name="leaf" script="S"/></Delay>')
    assert h.tick() == {"delay": R, "leaf": INV}
    assert h.tick() == {"delay": R, "leaf": INV}
    assert h.tick() == {"delay": S, "leaf": S}  # t = 40 ms


def test_sleep_and_constant_leaves() -> None:
    h = Harness(
        '<Sequence name="seq"><Sleep name="sleep" msec="50"/><AlwaysSuccess name="ok"/>'
        '<ForceSuccess name="fs"><AlwaysFailure name="ko"/></ForceSuccess></Sequence>'
    )
    waiting = {"seq": R, "sleep": R, "ok": INV, "fs": INV, "ko": INV}
    assert [h.tick() for _ in range(3)] == [waiting] * 3  # t = 0, 20, 40 ms
    assert h.tick() == {"seq": S, "sleep": S, "ok": S, "fs": S, "ko": F}


def test_timed_nodes_need_a_clock() -> None:
    h = Harness('<Sleep name="sleep" msec="50"/>', with_clock=False)
    with pytest.raises(ClockError, match="needs a clock"):
        h.tick()


def test_clock_given_at_load_time_needs_no_setup() -> None:
    clock = ManualClock()
    text = '<root BTCPP_format="4"><BehaviorTree ID="T"><Sleep msec="20"/></BehaviorTree></root>'
    root = load_tree_string(text, _registry(), clock=clock)
    root.tick_once()
    assert root.status == R
    clock.advance(TICK_S)
    root.tick_once()
    assert root.status == S


def test_subtree_mirrors_its_root() -> None:
    text = (
        '<root BTCPP_format="4" main_tree_to_execute="Main">'
        '<BehaviorTree ID="Main"><SubTree ID="Inner" name="sub"/></BehaviorTree>'
        '<BehaviorTree ID="Inner"><Scripted name="leaf" script="R,F"/></BehaviorTree></root>'
    )
    root = load_tree_string(text, _registry())
    root.tick_once()
    assert (root.status, root.children[0].status) == (R, R)
    root.tick_once()
    assert (root.status, root.children[0].status) == (F, F)


# --- reference ownership -------------------------------------------------------------------------

DRIVE_MISSION = (
    '<ReactiveFallback name="mission">'
    '<ReactiveSequence name="branch"><Flag name="visible" flag="{visible}"/>'
    '<Drive name="approach" v_forward="0.5" careful="{careful}"/></ReactiveSequence>'
    '<Drive name="search" v_forward="0.1" careful="{careful}"/>'
    "</ReactiveFallback>"
)


def _drive_mission(careful: bool) -> Harness:
    mission = DRIVE_MISSION.replace("{careful}", "true" if careful else "false")
    return Harness(mission)


def test_preempted_leaf_does_not_clobber_the_new_leafs_references() -> None:
    h = _drive_mission(careful=True)
    _set_flag("/visible", False)
    h.tick()
    assert h.refs.base.v_forward == 0.1
    _set_flag("/visible", True)
    assert h.tick() == {"mission": R, "branch": R, "visible": S, "approach": R, "search": INV}
    assert h.refs.base.v_forward == 0.5  # search's terminate() came after and left it alone
    assert h.refs.base.gait is GaitMode.TROT
    assert h.nodes["approach"].owner.owns(BASE)
    assert not h.nodes["search"].owner.owns(BASE)


def test_a_blind_reset_in_terminate_would_clobber_them() -> None:
    h = _drive_mission(careful=False)
    _set_flag("/visible", False)
    h.tick()
    _set_flag("/visible", True)
    h.tick()
    assert h.nodes["approach"].status == R
    assert h.refs.base.v_forward == 0.0  # the hazard the ownership rule exists for


def test_owner_halted_first_releases_before_the_next_leaf_writes() -> None:
    h = _drive_mission(careful=True)
    _set_flag("/visible", True)
    h.tick()
    _set_flag("/visible", False)
    h.tick()  # approach is halted (still the owner: stops the base), then search starts
    assert h.refs.base.v_forward == 0.1
    assert h.nodes["search"].owner.owns(BASE)


def test_interrupting_the_tree_leaves_a_safe_reference() -> None:
    h = _drive_mission(careful=True)
    _set_flag("/visible", True)
    h.tick()
    h.root.stop(Status.INVALID)  # e.g. the mission is aborted
    assert all(node.status == INV for node in h.nodes.values())
    assert h.refs.base == BaseReference()  # the owner released with its fallback: stand still


def test_reference_owner_tells_equal_writes_apart() -> None:
    refs = References()
    first, second = ReferenceOwner("first"), ReferenceOwner("second")
    first.bind(refs)
    second.bind(refs)
    command = BaseReference(v_forward=0.2)
    first.write(BASE, command)
    assert refs.base == command and refs.base is not command  # a private copy
    assert first.owns(BASE) and first.owned_parts() == (BASE,)
    second.write(BASE, command)  # equal value, different writer
    assert not first.owns(BASE) and second.owns(BASE)
    assert first.release(BASE, BaseReference()) is False
    assert refs.base.v_forward == 0.2
    assert second.release(BASE, BaseReference()) is True
    assert refs.base == BaseReference() and not second.owns(BASE)


def test_reference_owner_release_without_fallback_keeps_the_last_value() -> None:
    refs = References()
    owner = ReferenceOwner("grasp")
    owner.bind(refs)
    owner.write(ReferencePart.GRIPPER, GripperReference(opening=0.0))
    assert owner.release(ReferencePart.GRIPPER) is True
    assert refs.gripper.opening == 0.0 and owner.owned_parts() == ()


def test_reference_owner_errors() -> None:
    owner = ReferenceOwner("leaf")
    with pytest.raises(OwnershipError, match="pass refs= to setup"):
        owner.write(BASE, BaseReference())
    owner.bind(References())
    with pytest.raises(OwnershipError, match="base takes a BaseReference"):
        owner.write(BASE, GripperReference())  # type: ignore[arg-type]
    assert not owner.owns(BASE)


# --- ticking on sim time -------------------------------------------------------------------------


def test_ticker_gives_every_node_the_snapshot_time() -> None:
    text = (
        '<root BTCPP_format="4"><BehaviorTree ID="T">'
        '<Timeout name="timeout" msec="60"><Scripted name="leaf" script="R" then="R"/></Timeout>'
        "</BehaviorTree></root>"
    )
    ticker = TreeTicker(load_tree_string(text, _registry()), restart_when_done=True)
    ticker.setup(journal=[])
    statuses = [ticker.tick(k * TICK_S) for k in range(5)]  # t = 0, 20, 40, 60, 80 ms
    assert statuses == [R, R, R, F, R]  # times out at 60 ms, then starts over
    assert ticker.n_ticks == 5 and ticker.clock() == 4 * TICK_S
    with pytest.raises(ValueError, match="backwards"):
        ticker.tick(0.0)


def test_ticker_active_path_snapshot_and_halt() -> None:
    ticker = TreeTicker(_drive_mission(careful=True).root)
    refs = References()
    ticker.setup(refs=refs)  # re-binds the leaves to these references
    _set_flag("/visible", False)
    ticker.tick(0.0)
    assert ticker.active_path() == ("mission", "search")
    _set_flag("/visible", True)
    ticker.tick(TICK_S)
    assert ticker.active_path() == ("mission", "branch", "approach")
    snapshot = ticker.snapshot()
    assert "approach [*]" in snapshot and "search [-]" in snapshot
    ticker.halt()
    assert ticker.active_path() == () and ticker.status == INV
    assert refs.base == BaseReference()


def test_ticker_does_not_restart_a_finished_mission() -> None:
    text = (
        '<root BTCPP_format="4"><BehaviorTree ID="T">'
        '<Scripted name="leaf" script="R,S"/></BehaviorTree></root>'
    )
    journal: Journal = []
    ticker = TreeTicker(load_tree_string(text, _registry()))
    ticker.setup(journal=journal)
    assert [ticker.tick(k * TICK_S) for k in range(4)] == [R, S, S, S]
    assert ticker.done and ticker.n_ticks == 2
    assert [event.what for event in journal].count("update") == 2
    again = TreeTicker(load_tree_string(text, _registry()), restart_when_done=True)
    again.setup()
    assert [again.tick(k * TICK_S) for k in range(3)] == [R, S, S]
    assert again.n_ticks == 3


# --- the mission tree (trees/sag.xml) on stub leaves ---------------------------------------------

SAG_TREE = Path(__file__).resolve().parents[1] / "trees" / "sag.xml"


class Side(enum.Enum):
    A = "A"
    B = "B"


class Posture(enum.Enum):
    HOME = "home"
    CARRY = "carry"
    HOLD = "hold"
    FOLD = "fold"


class Loss(enum.Enum):
    MISSED = "missed"
    DROPPED = "dropped"


def _target(direction: PortDirection = PortDirection.IN) -> Port:
    return Port("target", object, direction=direction)


#: the leaf contract of trees/sag.xml: ID -> ports (the mission registry must match it)
SAG_LEAVES: dict[str, tuple[Port, ...]] = {
    "ArmPosture": (Port("posture", Posture),),
    "FrontScan": (),
    "WristArc": (Port("to", Side),),
    "EndEffectorScan": (Port("at", Side),),
    "TurnBase": (Port("angle_deg", float, low=-360.0, high=360.0),),
    "MoveToVantage": (Port("step_m", float, 1.5, low=0.2), Port("timeout_s", float, 12.0)),
    "WristToSearchCircle": (_target(),),
    "AlignHeading": (_target(), Port("tolerance_deg", float, low=0.1)),
    "WalkToObject": (_target(), Port("distance_m", float, low=0.3)),
    "Gripper": (Port("opening_m", float, low=0.0, high=0.085),),
    "WristToObjectHeight": (_target(),),
    "WalkIntoWorkspace": (_target(),),
    "PitchToObject": (_target(),),
    "ComputeGraspPose": (_target(), Port("pose", object, direction=PortDirection.OUT)),
    "ReachGraspPose": (Port("pose", object),),
    "PitchBase": (
        Port("pitch_deg", float, low=-30.0, high=30.0),
        Port("keep_nose_up", bool, False),
    ),
    "BackOff": (_target(),),
    "LookForObject": (_target(), Port("return_to_sighting", bool, True)),
    "LookAtTheWay": (),
}


def _sag_stub_registry() -> Registry:
    """Every action takes two ticks; ObjectDetected follows the test's ``/visible`` flag."""
    registry = Registry()
    for node_id, ports in SAG_LEAVES.items():
        registry.register(node_id, _two_tick_action, ports)
    registry.register(
        "ObjectDetected",
        _visibility,
        (_target(PortDirection.OUT), Port("grace_msec", int, 0, low=0)),
        kind=LeafKind.CONDITION,
    )
    registry.register(  # the hand always senses the object here (recovery: test_tree_recovery)
        "GraspHeld",
        _always_held,
        (Port("on_loss", Loss, Loss.DROPPED),),
        kind=LeafKind.CONDITION,
    )
    registry.register(  # the legs never stop here (the safe stop: test_tree_safe_stop)
        "GaitRunning", _gait_runs, (), kind=LeafKind.CONDITION
    )
    registry.register(  # the way is known unless the test sets ``/way_unknown``
        "WaySeen", _WayKnown, (), kind=LeafKind.CONDITION
    )
    return registry


class _WayKnown(py_trees.behaviour.Behaviour):
    """SUCCESS unless the blackboard's ``/way_unknown`` is set."""

    def update(self) -> py_trees.common.Status:
        unknown = py_trees.blackboard.Blackboard.storage.get("/way_unknown", False)
        return py_trees.common.Status.FAILURE if unknown else py_trees.common.Status.SUCCESS


def _gait_runs(name: str) -> py_trees.behaviour.Behaviour:
    return py_trees.behaviours.Success(name=name)


def _always_held(name: str, on_loss: Loss) -> py_trees.behaviour.Behaviour:
    del on_loss
    return py_trees.behaviours.Success(name=name)


def _two_tick_action(name: str, **_ports: typing.Any) -> ScriptedLeaf:
    return ScriptedLeaf(name, "R,S", restart=True)


def _visibility(name: str, target: BlackboardRef, grace_msec: int) -> FlagCondition:
    assert target.key == "/object" and grace_msec >= 0
    return FlagCondition(name, BlackboardRef(Port("flag", bool), "/visible", name))


def _run_until(ticker: TreeTicker, leaf: str, limit: int = 200) -> None:
    for _ in range(limit):
        if ticker.active_path()[-1:] == (leaf,):
            return
        ticker.tick(ticker.clock() + TICK_S)
    raise AssertionError(f"{leaf} never ran; active {ticker.active_path()}")


def test_sag_tree_returns_to_search_when_the_object_is_lost_and_then_grasps() -> None:
    journal: Journal = []
    ticker = TreeTicker(load_tree(SAG_TREE, _sag_stub_registry()))
    ticker.setup(journal=journal)
    nodes = {node.name: node for node in ticker.root.iterate()}
    _set_flag("/visible", False)
    ticker.tick(0.0)
    _run_until(ticker, "scan_at_B")
    assert ticker.active_path()[:5] == (
        "sag",
        "mission_attempts",
        "search_approach_grasp_carry",
        "Search",
        "search",
    )
    _set_flag("/visible", True)
    ticker.tick(ticker.clock() + TICK_S)  # detection pre-empts the scan; Approach starts at once
    assert ticker.active_path()[-3:] == ("approach_turn", "approach_steps", "wrist_toward_object")
    assert (nodes["object_found"].status, nodes["scan_passes"].status) == (S, INV)
    assert nodes["scan_at_B"].status == INV
    _run_until(ticker, "align_heading")
    _set_flag("/visible", False)  # lost during Approach
    journal.clear()
    ticker.tick(ticker.clock() + TICK_S)
    # the running attempt failed, so mission_attempts restarts it in the same tick (BT.CPP
    # RetryNode): back to Search, from the arm's home posture
    assert ticker.active_path()[-2:] == ("scan", "arm_home")
    assert (nodes["search_approach_grasp_carry"].status, nodes["mission_attempts"].status) == (
        R,
        R,
    )
    assert [nodes[n].status for n in ("object_in_view", "approach", "align_heading")] == [INV] * 3
    calls = [(event.leaf, event.what) for event in journal]
    assert calls.index(("align_heading", "terminate")) < calls.index(("arm_home", "initialise"))
    _set_flag("/visible", True)
    _run_until(ticker, "reach_open_loop")
    journal.clear()
    _set_flag("/visible", False)  # too close to see: the open-loop reach is not interrupted
    while not ticker.done:
        ticker.tick(ticker.clock() + TICK_S)
    assert ticker.status == S
    started = [event.leaf for event in journal if event.what == "initialise"]
    assert started == ["close_gripper", "level_base", "carry_posture"]  # held: no recovery


def test_sag_tree_grasp_phase_is_reactive_until_the_reach() -> None:
    ticker = TreeTicker(load_tree(SAG_TREE, _sag_stub_registry()))
    ticker.setup()
    _set_flag("/visible", True)
    ticker.tick(0.0)
    _run_until(ticker, "pitch_to_object")
    _set_flag("/visible", False)
    # each of the 3 grasp attempts fails on its guard (a tick each, or all in one tick with
    # BT.CPP's retry), then the mission starts over from Search
    _run_until(ticker, "arm_home", limit=5)
    assert ticker.active_path()[-2:] == ("scan", "arm_home")


def test_sag_tree_looks_at_an_unknown_way_unguarded_then_walks_guarded() -> None:
    """Where the way is unknown, the Approach looks at it after the turn with the object out
    of view (its guard does not run), finds the object again and walks, guarded again."""
    ticker = TreeTicker(load_tree(SAG_TREE, _sag_stub_registry()))
    ticker.setup()
    nodes = {node.name: node for node in ticker.root.iterate()}
    _set_flag("/visible", True)
    _set_flag("/way_unknown", True)
    try:
        ticker.tick(0.0)
        _run_until(ticker, "look_at_floor_ahead")
        _set_flag("/visible", False)  # the camera is on the floor: no guard fails the Approach
        ticker.tick(ticker.clock() + TICK_S)
        assert ticker.active_path()[-1] == "look_back_at_object"
        assert nodes["approach"].status == R
        _set_flag("/visible", True)
        _run_until(ticker, "walk_to_object")
        assert ticker.active_path()[-2:] == ("approach_walk", "walk_to_object")
        _set_flag("/visible", False)  # lost while walking: the walk's guard fails the Approach
        ticker.tick(ticker.clock() + TICK_S)
        assert ticker.active_path()[-2:] == ("scan", "arm_home")
    finally:
        _set_flag("/way_unknown", False)
