"""``sag compile``: its runs are scenarios that load, and the kernel registry it reports from."""

from __future__ import annotations

from sag_app.compiled import kernels, start
from sag_app.precompile import RUNS
from sag_app.scenario import load_scenario


def test_the_compile_runs_are_scenarios_that_load() -> None:
    for name, duration_s, overrides in RUNS:
        scenario = load_scenario(name, [f"sim.duration_s={duration_s}", *overrides])
        assert scenario.sim.duration_s == duration_s


def test_the_registry_names_every_kernel_with_its_compiled_signatures() -> None:
    import sag_app.control.fastmath  # noqa: F401 - a module of kernels

    start()
    found = kernels()
    assert found["sag_app.compiled._first"] >= 1  # called: one signature at least
    assert any(name.startswith("sag_app.control.fastmath.") for name in found)
