"""BehaviorTree.CPP's ``Parallel`` (success / failure thresholds) on py_trees."""

from __future__ import annotations

import typing

import py_trees
from py_trees.common import Status


def resolve_threshold(count: int, n_children: int) -> int:
    """BehaviorTree.CPP threshold: ``count`` if >= 0, else ``n_children + count + 1`` (-1 = all)."""
    return count if count >= 0 else max(n_children + count + 1, 0)


class CountThresholds(py_trees.common.ParallelPolicy.Base):
    """The policy of :class:`ThresholdParallel` (its class name is what tree pictures show).

    Args:
        success_count: successes needed, negative = relative to the number of children.
        failure_count: failures that fail the node, negative = relative.
    """

    def __init__(self, success_count: int, failure_count: int) -> None:
        super().__init__(synchronise=True)
        self.success_count = success_count
        self.failure_count = failure_count


class ThresholdParallel(py_trees.composites.Parallel):
    """Tick all children every tick; finish on a count of successes or failures.

    BehaviorTree.CPP v4 semantics: a child that has finished is not ticked again until this node
    finishes. After each child's tick, SUCCESS when at least ``success_count`` children
    succeeded; FAILURE when ``failure_count`` children failed or success became impossible.
    Children still RUNNING are then halted (INVALID); finished ones keep their status for
    introspection. A negative count is relative to the number of children (-1 = all).

    Args:
        name: node name.
        success_count: successes needed (BT.CPP ``success_count``, default -1 = all).
        failure_count: failures that fail the node (BT.CPP ``failure_count``, default 1).
        children: child behaviours.
    """

    status: Status

    def __init__(
        self,
        name: str,
        success_count: int = -1,
        failure_count: int = 1,
        children: typing.Sequence[py_trees.behaviour.Behaviour] | None = None,
    ) -> None:
        policy = CountThresholds(success_count, failure_count)
        super().__init__(name=name, policy=policy, children=children)
        self.success_count = success_count
        self.failure_count = failure_count

    @property
    def success_threshold(self) -> int:
        """Successes needed, resolved against the number of children."""
        return resolve_threshold(self.success_count, len(self.children))

    @property
    def failure_threshold(self) -> int:
        """Failures that fail this node, resolved against the number of children."""
        return resolve_threshold(self.failure_count, len(self.children))

    def validate_policy_configuration(self) -> None:
        """Raise when a threshold can never be reached with the current children."""
        n_children = len(self.children)
        for label, threshold in (
            ("success_count", self.success_threshold),
            ("failure_count", self.failure_threshold),
        ):
            if not 1 <= threshold <= n_children:
                raise RuntimeError(
                    f"{self.name}: {label} resolves to {threshold}, needs 1..{n_children}"
                )

    def tick(self) -> typing.Iterator[py_trees.behaviour.Behaviour]:
        """Tick unfinished children in order, deciding after each one."""
        if self.status != Status.RUNNING:
            for child in self.children:
                if child.status != Status.INVALID:
                    child.stop(Status.INVALID)
            self.current_child = None
            self.initialise()
        for child in self.children:
            if child.status in (Status.SUCCESS, Status.FAILURE):
                continue
            yield from child.tick()
            self.current_child = child
            verdict = self._verdict()
            if verdict is not None:
                self.stop(verdict)
                yield self
                return
        self.status = Status.RUNNING
        yield self

    def _verdict(self) -> Status | None:
        statuses = [child.status for child in self.children]
        n_success = statuses.count(Status.SUCCESS)
        n_failure = statuses.count(Status.FAILURE)
        if n_success >= self.success_threshold:
            return Status.SUCCESS
        impossible = len(self.children) - n_failure < self.success_threshold
        if impossible or n_failure >= self.failure_threshold:
            return Status.FAILURE
        return None
