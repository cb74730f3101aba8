"""Random trees (hypothesis): our loader and BehaviorTree.CPP 4 agree on every tick.

Trees of depth <= 5 over the untimed built-ins (Timeout and Delay run on BT.CPP's wall clock:
see tests/test_bt_conformance.py), with random leaf scripts; per tick the root status and the
ordered leaf ticks and halts must be identical. The examples are derandomized so that CI is
repeatable; ``SAG_BT_EXAMPLES=5000`` explores further.
"""

from __future__ import annotations

import os
import typing

import pytest
from bt_conformance_harness import document, format_trace, run_btcpp, run_sag
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

pytest.importorskip(
    "behaviortreepy",
    reason="behaviortreepy (BehaviorTree.CPP 4 bindings) is not installed or does not load "
    "(wheels: Linux x86_64 only); "
    "the conformance suite needs the real engine",
    exc_type=ImportError,  # also a wheel that is installed but does not load
)

MAX_DEPTH = 5
MAX_STEPS = 10
N_TICKS = 15
EXAMPLES = int(os.environ.get("SAG_BT_EXAMPLES", "150"))

COMPOSITES = ("Sequence", "Fallback", "ReactiveSequence", "ReactiveFallback", "Parallel")
DECORATORS = ("Inverter", "ForceSuccess", "ForceFailure", "RetryUntilSuccessful", "Repeat")

Draw = typing.Callable[[st.SearchStrategy[typing.Any]], typing.Any]


def _leaf(draw: Draw, scripts: dict[str, str]) -> str:
    if len(scripts) >= MAX_STEPS or draw(st.integers(0, 9)) == 0:
        return draw(st.sampled_from(["<AlwaysSuccess/>", "<AlwaysFailure/>"]))
    name = f"s{len(scripts)}"
    scripts[name] = draw(st.text(alphabet="SFR", min_size=1, max_size=6))
    return f'<Step name="{name}"/>'


def _threshold(draw: Draw, n_children: int) -> int:
    return draw(st.sampled_from([*range(1, n_children + 1), *range(-n_children, 0)]))


def _node(draw: Draw, depth: int, scripts: dict[str, str]) -> str:
    if depth == MAX_DEPTH or (depth > 1 and draw(st.integers(0, 2)) == 0):
        return _leaf(draw, scripts)
    tag = draw(st.sampled_from(COMPOSITES + DECORATORS))
    if tag in DECORATORS:
        attrs = ""
        if tag in ("RetryUntilSuccessful", "Repeat"):
            port = "num_attempts" if tag == "RetryUntilSuccessful" else "num_cycles"
            attrs = f' {port}="{draw(st.sampled_from([-1, 1, 2, 3]))}"'
        return f"<{tag}{attrs}>{_node(draw, depth + 1, scripts)}</{tag}>"
    n_children = draw(st.integers(2 if tag == "Parallel" else 1, 3))
    children = "".join(_node(draw, depth + 1, scripts) for _ in range(n_children))
    attrs = ""
    if tag == "Parallel":
        success, failure = _threshold(draw, n_children), _threshold(draw, n_children)
        attrs = f' success_count="{success}" failure_count="{failure}"'
    return f"<{tag}{attrs}>{children}</{tag}>"


@st.composite
def random_trees(draw: Draw) -> tuple[str, dict[str, str]]:
    """A tree body of depth <= MAX_DEPTH and the scripts of its leaves."""
    scripts: dict[str, str] = {}
    body = _node(draw, 1, scripts)
    return body, scripts


@settings(
    max_examples=EXAMPLES,
    deadline=None,
    derandomize="SAG_BT_EXAMPLES" not in os.environ,
    suppress_health_check=[HealthCheck.too_slow],
)
@given(random_trees())
def test_random_trees_tick_alike(tree: tuple[str, dict[str, str]]) -> None:
    body, scripts = tree
    xml = document(body)
    ours = run_sag(xml, scripts, N_TICKS, 0.02)
    theirs = run_btcpp(xml, scripts, N_TICKS, 0.02)
    assert ours == theirs, (
        f"\n{body}\nscripts {scripts}\nsag:\n{format_trace(ours)}\nBT.CPP:\n{format_trace(theirs)}"
    )
