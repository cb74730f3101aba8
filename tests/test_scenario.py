"""Scenario files: validation errors name the file and the key; overrides are validated too."""

from __future__ import annotations

from pathlib import Path

import pytest

from sag_app.config import build, to_dict
from sag_app.errors import ConfigError
from sag_app.scenario import Scenario, Task, load_scenario, resolve_path, scenario_names


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    return path


def test_every_shipped_scenario_loads() -> None:
    names = scenario_names()
    assert "settle" in names
    for name in names:
        scenario = load_scenario(name)
        assert scenario.name == name
        assert scenario.description, f"{name} has no description"


def test_unknown_key_names_file_and_key(tmp_path: Path) -> None:
    path = _write(tmp_path, "[sim]\nduraton_s = 3\n")
    with pytest.raises(
        ConfigError, match=r"bad\.toml: key 'sim\.duraton_s': unknown key.*duration_s"
    ):
        load_scenario(str(path))


def test_wrong_type_is_rejected(tmp_path: Path) -> None:
    path = _write(tmp_path, '[sim]\nduration_s = "long"\n')
    with pytest.raises(ConfigError, match=r"key 'sim\.duration_s': expected float"):
        load_scenario(str(path))


def test_out_of_range_is_rejected(tmp_path: Path) -> None:
    path = _write(tmp_path, "[camera]\nrate_hz = 0.0\n")
    with pytest.raises(ConfigError, match=r"key 'camera\.rate_hz': value 0\.0 out of range"):
        load_scenario(str(path))


def test_bad_enum_lists_valid_values(tmp_path: Path) -> None:
    path = _write(tmp_path, 'task = "dance"\n')
    with pytest.raises(ConfigError, match=r"key 'task': 'dance' is not one of \['settle'"):
        load_scenario(str(path))


def test_array_of_tables_is_validated_per_entry(tmp_path: Path) -> None:
    text = "[[disturbances]]\nbody = 'trunk'\n[[disturbances]]\nforce_n = [1.0, 2.0]\n"
    with pytest.raises(ConfigError, match=r"key 'disturbances\[1\]\.force_n': expected 3 values"):
        load_scenario(str(_write(tmp_path, text)))


def test_toml_syntax_error_names_line(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"bad\.toml: .*line 2"):
        load_scenario(str(_write(tmp_path, "[sim]\nduration_s = = 3\n")))


def test_cross_field_check(tmp_path: Path) -> None:
    path = _write(tmp_path, "[sim]\ntree_period_s = 0.0205\n")
    with pytest.raises(ConfigError, match="integer multiple"):
        load_scenario(str(path))


def test_overrides_are_typed_and_validated() -> None:
    scenario = load_scenario("settle", ["sim.duration_s=1.5", "seed=11", "settle.kp=0"])
    assert scenario.sim.duration_s == 1.5
    assert scenario.seed == 11
    assert scenario.settle.kp == 0.0
    with pytest.raises(ConfigError, match=r"--set.*key 'sim\.nope'"):
        load_scenario("settle", ["sim.nope=1"])
    with pytest.raises(ConfigError, match="expected dotted.key=value"):
        load_scenario("settle", ["sim.duration_s"])


def test_unknown_scenario_lists_valid_names() -> None:
    with pytest.raises(ConfigError, match=r"unknown scenario 'nope'; valid names: .*settle"):
        resolve_path("nope")


def test_round_trip_through_plain_values() -> None:
    scenario = load_scenario("settle")
    again = build(Scenario, to_dict(scenario), "round-trip")
    assert again == scenario
    assert again.task is Task.SETTLE
