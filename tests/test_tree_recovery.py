"""The mission tree (trees/sag.xml) tick by tick with puppet leaves: every recovery transition.

Each mission leaf ID is replaced by a :class:`Puppet` with the same ports whose statuses are
scripted per ``update()`` call (py_trees' ``StatusQueue`` style), so the tree's own logic is
tested without a simulator. Statuses are asserted after every tick, INVALID included.

Retries: a RetryUntilSuccessful whose child fails either restarts it on the next tick (our
decorator today) or in the same tick (BehaviorTree.CPP); :meth:`Harness.tick_through` ticks
past a restart whichever it is, so the statuses asserted afterwards hold for both.
"""

from __future__ import annotations

import typing
from collections.abc import Callable
from pathlib import Path

import py_trees
import pytest
from py_trees.common import Status

from sag_app.mission.leaf_registry import build_registry
from sag_app.tree.clock import ManualClock
from sag_app.tree.leaves import Sleep
from sag_app.tree.loader import load_tree
from sag_app.tree.registry import Registry
from sag_app.tree.scripted import Event, Journal, parse_script

S, F, R, INV = Status.SUCCESS, Status.FAILURE, Status.RUNNING, Status.INVALID
TREE = Path(__file__).parents[1] / "trees" / "sag.xml"
GRASP_ATTEMPTS, MISSION_ATTEMPTS = 3, 5  # num_attempts in trees/sag.xml
CARRY_HOLD_TICKS = 100  # hold_in_carry: 2000 ms at the harness's 20 ms a tick


class Puppet(py_trees.behaviour.Behaviour):
    """A stand-in for any mission leaf: the next status of its script on each ``update()``."""

    def __init__(self, name: str, **ports: typing.Any) -> None:
        super().__init__(name=name)
        self.ports = ports
        self.script: list[Status] = []
        self.then = S
        self.journal: Journal = []

    def play(self, script: str, then: str = "S") -> None:
        """Statuses for the next updates (``"R,R,F"``), then ``then`` forever."""
        self.script = list(parse_script(script))
        self.then = parse_script(then)[0]

    def setup(self, **kwargs: typing.Any) -> None:
        self.journal = kwargs["journal"]

    def initialise(self) -> None:
        self.journal.append(Event(self.name, "initialise"))

    def update(self) -> Status:
        status = self.script.pop(0) if self.script else self.then
        self.journal.append(Event(self.name, "update", status))
        return status

    def terminate(self, new_status: Status) -> None:
        self.journal.append(Event(self.name, "terminate", new_status))


def puppet_registry() -> Registry:
    """Every mission leaf ID with its real ports, built as a :class:`Puppet`."""
    real, out = build_registry(), Registry()
    for node_id in real.ids:
        spec = real.spec(node_id)
        out.register(node_id, Puppet, spec.ports.values(), kind=spec.kind)
    return out


class Harness:
    """trees/sag.xml with puppets; ``tick()`` returns every node's status."""

    def __init__(self) -> None:
        self.root = load_tree(TREE, puppet_registry())
        self.clock = ManualClock()
        self.journal: Journal = []
        self.tree = py_trees.trees.BehaviourTree(self.root)
        self.tree.setup(journal=self.journal, clock=self.clock)
        self.nodes = {node.name: node for node in self.root.iterate()}
        self.history: Journal = []

    def leaf(self, name: str) -> Puppet:
        node = self.nodes[name]
        assert isinstance(node, Puppet)
        return node

    def tick(self) -> dict[str, Status]:
        self.journal.clear()
        self.tree.tick()
        self.history += self.journal
        self.clock.advance(0.02)
        return {name: node.status for name, node in self.nodes.items()}

    def tick_through(self, retry: str) -> dict[str, Status]:
        """Tick; if ``retry`` only counted a failure this tick, tick once more."""
        statuses = self.tick()
        node = self.nodes[retry]
        if node.status == R and node.children[0].status in (F, INV):
            statuses = self.tick()
        return statuses

    def tick_until(self, done: Callable[[], bool], limit: int = 50) -> int:
        """Tick until ``done()``; the number of ticks."""
        for n in range(1, limit + 1):
            self.tick()
            if done():
                return n
        raise AssertionError("the tree never got there")

    def count(self, leaf: str, what: str) -> int:
        return sum(1 for e in self.history if (e.leaf, e.what) == (leaf, what))


def expect(statuses: dict[str, Status], **want: Status) -> None:
    got = {name: statuses[name] for name in want}
    assert got == want


@pytest.fixture(autouse=True)
def _clean_blackboard() -> typing.Iterator[None]:
    py_trees.blackboard.Blackboard.clear()
    yield
    py_trees.blackboard.Blackboard.clear()


def test_every_mission_leaf_is_a_puppet() -> None:
    h = Harness()
    leaves = [n for n in h.root.iterate() if not n.children]
    builtin = [n for n in leaves if isinstance(n, Sleep)]  # BT.CPP's own, on the sim clock
    assert [n.name for n in builtin] == ["hold_in_carry"]
    assert leaves and all(isinstance(n, Puppet) for n in leaves if n not in builtin)


def test_grasp_missed_opens_backs_off_reacquires_and_retries_from_the_servoed_part() -> None:
    h = Harness()
    h.leaf("grasp_held").play("F")  # the first close senses nothing in the hand
    h.leaf("back_off").play("R")
    h.leaf("reacquire").play("R")
    h.leaf("carry_posture").play("R")
    expect(
        h.tick(),
        mission_attempts=R,
        Search=S,
        Approach=S,
        Grasp=R,
        grasp_attempts=R,
        grasp_servo=S,
        reach_and_close=F,
        grasp_held=F,
        next_attempt=R,
        release=S,
        back_off=R,
        reacquire=INV,
        Carry=INV,
        still_held=INV,
    )
    # the memory Fallback resumes its running child; the failed one is only cleared
    expect(
        h.tick(),
        back_off=S,
        reacquire=R,
        reacquire_time_limit=R,
        reach_and_close=INV,
        grasp_held=INV,
        next_attempt=R,
    )
    assert ("open_gripper", "initialise") not in [(e.leaf, e.what) for e in h.journal]
    h.history.clear()
    statuses = h.tick_through("grasp_attempts")  # reacquired: the attempt fails, a new one
    expect(
        statuses,
        mission_attempts=R,
        Search=S,
        Grasp=S,
        grasp_attempts=S,
        grasp_servo=S,
        grasp_held=S,
        reach_and_close=S,
        next_attempt=INV,
        back_off=INV,
        reacquire=INV,
        Carry=R,
        still_held=S,
        carry_posture=R,
    )
    assert h.count("open_gripper", "initialise") == 1  # from the servoed part of the Grasp
    assert h.count("object_still_in_view", "update") == 1
    assert h.count("object_found", "update") == 0  # not from Search
    assert h.count("reacquire", "update") == 1


def test_drop_while_carrying_fails_carry_and_the_mission_grasps_again() -> None:
    h = Harness()
    h.leaf("carry_posture").play("R,R")
    h.leaf("still_held").play("S,F")  # held, then the hand senses nothing: a drop
    h.leaf("wrist_toward_object").play("S,R")
    carrying = h.tick()
    expect(carrying, mission_attempts=R, Grasp=S, Carry=R, still_held=S, carry_posture=R)
    statuses = h.tick_through("mission_attempts")
    expect(
        statuses,
        mission_attempts=R,
        Search=S,
        Approach=R,
        wrist_toward_object=R,
        Grasp=INV,
        Carry=INV,
        still_held=INV,
        carry_posture=INV,
    )
    assert h.count("carry_posture", "terminate") == 1
    assert h.count("object_found", "update") == 2  # re-acquired by the Search's condition
    h.leaf("still_held").play("S")
    h.leaf("carry_posture").play("S")
    h.tick_until(lambda: h.nodes["mission_attempts"].status != R, limit=CARRY_HOLD_TICKS + 5)
    final = {name: node.status for name, node in h.nodes.items()}
    expect(final, mission_attempts=S, Approach=S, Grasp=S, Carry=S, still_held=S, hold_in_carry=S)


def test_a_loss_while_carrying_opens_and_backs_off_before_the_mission_starts_over() -> None:
    h = Harness()
    h.leaf("carry_posture").play("R,R")
    h.leaf("still_held").play("S,F")  # held, then the hand senses nothing
    h.leaf("open_after_loss").play("R")
    h.leaf("back_off_after_loss").play("R")
    expect(h.tick(), Carry=R, carry=R, still_held=S, carry_posture=R, carry_lost=INV)
    # the loss: the posture is halted, the gripper opens; nothing else runs yet
    expect(
        h.tick(),
        mission_attempts=R,
        Grasp=S,
        Carry=R,
        carry=F,
        still_held=F,
        carry_posture=INV,
        carry_lost=R,
        open_after_loss=R,
        back_off_after_loss=INV,
        Search=S,
        Approach=S,
    )
    assert h.count("object_found", "update") == 1  # the Search has not started over
    expect(h.tick(), open_after_loss=S, back_off_after_loss=R, Carry=R, carry=INV)
    h.leaf("wrist_toward_object").play("R")
    statuses = h.tick_through("mission_attempts")  # backed off: Carry fails, a new attempt
    expect(
        statuses,
        mission_attempts=R,
        Search=S,
        Approach=R,
        wrist_toward_object=R,
        Carry=INV,
        carry_lost=INV,
        back_off_after_loss=INV,
    )
    assert h.count("open_after_loss", "initialise") == 1
    assert h.count("back_off_after_loss", "update") == 2
    assert h.count("object_found", "update") == 2  # re-acquired by the Search's condition


def test_a_back_off_after_a_loss_that_cannot_get_there_is_bounded() -> None:
    h = Harness()
    h.leaf("still_held").play("S,F")
    h.leaf("carry_posture").play("R")
    h.leaf("back_off_after_loss").play("R", then="R")
    h.leaf("wrist_toward_object").play("S", then="R")
    h.tick_until(lambda: h.count("wrist_toward_object", "initialise") == 2, limit=300)
    assert 4.0 <= h.clock() <= 4.2  # the time limit, then the next attempt's Approach
    assert h.nodes["back_off_after_loss"].status == INV
    assert h.count("back_off_after_loss", "terminate") >= 1


def test_grasp_attempts_exhausted_falls_back_to_search() -> None:
    h = Harness()
    h.leaf("grasp_held").play("F", then="F")  # every close misses
    h.leaf("object_found").play("S", then="F")  # after the Grasp gives up, Search must scan
    h.leaf("arm_home").play("R", then="R")
    ticks = h.tick_until(lambda: h.nodes["arm_home"].status == R)
    assert ticks <= GRASP_ATTEMPTS + 1
    assert h.count("grasp_held", "update") == GRASP_ATTEMPTS
    assert h.count("reacquire", "update") == GRASP_ATTEMPTS  # each miss recovers first
    statuses = {name: node.status for name, node in h.nodes.items()}
    expect(
        statuses,
        mission_attempts=R,
        Search=R,
        object_found=F,
        scan_passes=R,
        arm_home=R,
        Approach=INV,
        Grasp=INV,
        grasp_attempts=INV,
        grasp_held=INV,
        Carry=INV,
    )


def test_mission_attempts_exhausted_ends_in_failure() -> None:
    h = Harness()
    h.leaf("grasp_held").play("F", then="F")
    h.tick_until(lambda: h.root.status == F, limit=100)
    assert h.count("grasp_held", "update") == GRASP_ATTEMPTS * MISSION_ATTEMPTS
    assert h.count("still_held", "update") == 0  # never carried anything
    statuses = {name: node.status for name, node in h.nodes.items()}
    assert statuses["mission_attempts"] == F
    assert R not in statuses.values()  # everything stopped


def test_root_succeeds_only_after_carrying_with_the_object_sensed() -> None:
    h = Harness()
    h.leaf("carry_posture").play("R,R,S")
    # the posture reached, the object must stay sensed for 2 s more
    ticks = [h.tick()["mission_attempts"] for _ in range(2 + CARRY_HOLD_TICKS + 1)]
    assert ticks == [R] * (2 + CARRY_HOLD_TICKS) + [S]
    assert h.count("still_held", "update") == 3 + CARRY_HOLD_TICKS
    assert h.count("carry_posture", "update") == 3  # not re-ticked while the hold runs


def test_a_drop_during_the_carry_hold_is_a_loss_not_a_success() -> None:
    h = Harness()
    h.leaf("carry_posture").play("S")
    h.leaf("still_held").play("S," * (CARRY_HOLD_TICKS // 2) + "F")  # drops halfway
    h.leaf("open_after_loss").play("R")
    statuses = [h.tick() for _ in range(CARRY_HOLD_TICKS // 2 + 1)]
    assert all(st["mission_attempts"] == R for st in statuses)
    assert statuses[-2]["hold_in_carry"] == R
    expect(statuses[-1], still_held=F, carry=F, hold_in_carry=INV, carry_lost=R, open_after_loss=R)
    assert h.count("open_after_loss", "initialise") == 1


def test_a_grasp_preparation_that_never_converges_fails_its_attempt_after_20_s() -> None:
    h = Harness()
    h.leaf("wrist_to_object_height").play("R", then="R")  # e.g. held off by a joint limit
    h.tick_until(lambda: h.count("wrist_to_object_height", "initialise") == 2, limit=1100)
    # halted by the first tick at t = 20 s; the next attempt starts then or one tick later
    assert 20.0 < h.clock() <= 20.06
    assert h.count("wrist_to_object_height", "terminate") >= 1
    assert h.nodes["grasp_attempts"].status == R  # the next attempt, not a stuck Grasp
    assert h.nodes["wrist_to_object_height"].status == R


def test_a_back_off_that_cannot_get_there_still_reacquires() -> None:
    h = Harness()
    h.leaf("grasp_held").play("F")
    h.leaf("back_off").play("R", then="R")
    h.leaf("reacquire").play("R", then="R")
    h.tick_until(lambda: h.nodes["reacquire"].status == R, limit=300)
    assert h.nodes["back_off"].status == INV and h.nodes["backed_off"].status == S
    assert h.clock() >= 4.0


# --- the safe stop: the legs stopped for a motor ---------------------------------------------

OPENERS = ("open_gripper", "release", "open_after_loss")  # the Gripper leaves that open
FOLD_LIMIT_S = 6.0  # fold_time_limit in trees/sag.xml


def test_a_gait_stop_while_walking_halts_the_mission_folds_the_arm_and_fails() -> None:
    h = Harness()
    h.leaf("walk_to_object").play("R", then="R")
    h.leaf("gait_running").play("S,S", then="F")
    h.leaf("fold_arm").play("R,R", then="S")
    for _ in range(2):
        expect(h.tick(), sag=R, gait_running=S, SafeStop=INV, Approach=R, walk_to_object=R)
    h.history.clear()
    expect(
        h.tick(),
        sag=R,
        gait_or_safe_stop=R,
        gait_running=F,
        SafeStop=R,
        safe_stop=R,
        fold_time_limit=R,
        fold_arm=R,
        mission_attempts=INV,
        Approach=INV,
        walk_to_object=INV,
    )
    calls = [(e.leaf, e.what) for e in h.history]
    # the fold writes its references before the walk is halted (its terminate then owns nothing)
    assert calls.index(("fold_arm", "update")) < calls.index(("walk_to_object", "terminate"))
    expect(h.tick(), sag=R, fold_arm=R, mission_attempts=INV)
    final = h.tick()
    expect(final, sag=F, gait_or_safe_stop=F, SafeStop=F, safe_stop=F, fold_arm=S)
    assert R not in final.values() and S not in (final["sag"], final["mission_attempts"])
    assert h.count("gait_running", "update") == 1  # since the stop: the Fallback resumes the fold
    assert not [e for e in h.history if e.leaf in OPENERS]  # the gripper is never opened
    assert h.tick()["sag"] == F  # and the tree stays failed


def test_a_gait_stop_during_the_carry_hold_is_never_a_success() -> None:
    h = Harness()
    h.leaf("carry_posture").play("S")
    h.leaf("gait_running").play("S," * (CARRY_HOLD_TICKS // 2), then="F")
    h.leaf("fold_arm").play("S")
    statuses = [h.tick() for _ in range(CARRY_HOLD_TICKS // 2 + 1)]
    assert statuses[-2]["hold_in_carry"] == R
    expect(statuses[-1], sag=F, mission_attempts=INV, hold_in_carry=INV, still_held=INV)
    assert all(st["sag"] != S for st in statuses)
    assert h.count("open_after_loss", "initialise") == h.count("release", "initialise") == 0


def test_a_fold_that_never_settles_still_ends_the_tree_in_failure() -> None:
    h = Harness()
    h.leaf("walk_to_object").play("R", then="R")
    h.leaf("gait_running").play("F", then="F")
    h.leaf("fold_arm").play("R", then="R")
    h.tick_until(lambda: h.root.status == F, limit=round(FOLD_LIMIT_S / 0.02) + 5)
    assert FOLD_LIMIT_S <= h.clock() <= FOLD_LIMIT_S + 0.06
    assert h.nodes["fold_arm"].status == INV and h.count("fold_arm", "terminate") == 1
    assert h.count("walk_to_object", "initialise") == 0  # the mission never started
