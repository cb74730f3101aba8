"""The 3D recording: every geom shape, a blueprint, a unique id, the servo and tree signals."""

from __future__ import annotations

import functools
import json
import logging
import operator
import re
import subprocess
import sys
import time
from pathlib import Path

import mujoco
import numpy as np
import pytest
import rerun as rr

from sag_app.app import RunOptions, assemble, run_scenario
from sag_app.errors import SimulationError
from sag_app.scenario import load_scenario
from sag_app.sim.loop import Handler, Simulation
from sag_app.sim.record_writer import RecordingError, RecordWriter, StreamSpec
from sag_app.sim.recorder import recording_id
from sag_app.sim.runner import SimRunner
from sag_app.sim.scene3d import geom_archetype, log_static_scene

SHAPES_XML = """
<mujoco>
  <asset><mesh name="tet" vertex="0 0 0  1 0 0  0 1 0  0 0 1"/></asset>
  <worldbody>
    <geom name="floor" type="plane" size="0 0 1" rgba="0.5 0.5 0.5 1"/>
    <body name="thing" pos="0 0 1">
      <freejoint/>
      <geom name="box" type="box" size="0.1 0.2 0.3" rgba="1 0 0 1"/>
      <geom name="cap" type="capsule" size="0.05 0.2" pos="0.5 0 0" euler="0 90 0"/>
      <geom name="cyl" type="cylinder" size="0.05 0.1" pos="0 0.5 0"/>
      <geom name="ball" type="sphere" size="0.1" pos="0 0 0.5"/>
      <geom name="egg" type="ellipsoid" size="0.1 0.2 0.3" pos="0 0 -0.5"/>
      <geom name="tet" type="mesh" mesh="tet" pos="1 1 0"/>
      <geom name="ghost" type="sphere" size="0.1" rgba="1 1 1 0"/>
    </body>
  </worldbody>
</mujoco>
"""


def rrd_print(path: Path) -> str:
    """``rerun rrd print -v`` of a recording (the CLI shipped in the rerun-sdk wheel)."""
    exe = Path(sys.executable).parent / "rerun"
    done = subprocess.run(
        [str(exe), "rrd", "print", "-v", str(path)], capture_output=True, text=True, check=True
    )
    return done.stdout


def test_every_geom_type_becomes_its_rerun_shape(tmp_path: Path) -> None:
    model = mujoco.MjModel.from_xml_string(SHAPES_XML)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    rec = rr.RecordingStream("test", recording_id="shapes")
    rec.save(str(tmp_path / "s.rrd"))
    assert log_static_scene(rec, model, data) == 7  # the invisible geom is left out
    rec.flush()
    text = rrd_print(tmp_path / "s.rrd")
    for entity, archetype in [("thing/box", "Boxes3D"), ("thing/cap", "Capsules3D"),
                              ("thing/cyl", "Cylinders3D"), ("thing/ball", "Ellipsoids3D"),
                              ("thing/egg", "Ellipsoids3D"), ("thing/tet", "Mesh3D"),
                              ("world/floor", "Boxes3D")]:  # fmt: skip
        line = next(ln for ln in text.splitlines() if f"/world/bodies/{entity} " in ln)
        assert archetype in line
    assert "thing/ghost" not in text and "ViewCoordinates" in text


def test_a_capsule_starts_at_one_end_of_its_axis() -> None:
    model = mujoco.MjModel.from_xml_string(SHAPES_XML)
    g = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "cap")
    shape = geom_archetype(model, g)
    start = np.asarray(shape.translations.as_arrow_array().to_pylist()[0])  # type: ignore[attr-defined]
    # axis along +x after euler 0 90 0: the end is half a length (0.2) back from the centre
    np.testing.assert_allclose(start, [0.3, 0.0, 0.0], atol=1e-6)


def test_recording_ids_are_unique_and_say_scenario_and_seed() -> None:
    a, b = recording_id("sag_bottle", 4, "{}"), recording_id("sag_bottle", 4, "{}")
    assert a != b and a.startswith("sag_bottle-s4-") and len(a.split("-")[-1]) == 8


BOTTLE_SHORT = ["sim.duration_s=0.6"]


@pytest.fixture(scope="module")
def bottle_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[str, str]:
    """``rrd print -v`` of a short recorded sag_bottle run, and its state hash."""
    out = tmp_path_factory.mktemp("bottle")
    metrics = run_scenario(load_scenario("sag_bottle", BOTTLE_SHORT), RunOptions(out))
    return rrd_print(out / "run.rrd"), metrics["state_hash"]


@pytest.fixture(scope="module")
def bottle_rrd(bottle_run: tuple[str, str]) -> str:
    return bottle_run[0]


def test_recording_does_not_change_the_trajectory(
    bottle_run: tuple[str, str], tmp_path: Path
) -> None:
    plain = run_scenario(load_scenario("sag_bottle", BOTTLE_SHORT), RunOptions(tmp_path, False))
    assert plain["state_hash"] == bottle_run[1]


def test_the_mission_recording_has_the_world_in_3d(bottle_rrd: str) -> None:
    for entity in ("world/bodies/trunk", "world/bodies/bottle", "world/bodies/stool",
                   "world/camera/image", "world/contacts/grf", "world/wrist",
                   "world/base_path/0000", "world/search/circle"):  # fmt: skip
        assert f"/{entity} " in bottle_rrd, entity
    assert "Pinhole" in bottle_rrd and "Arrows3D" in bottle_rrd and "Cylinders3D" in bottle_rrd


def test_the_recording_embeds_a_blueprint_and_the_tree_over_time(bottle_rrd: str) -> None:
    assert "Blueprint" in bottle_rrd and "ViewBlueprint" in bottle_rrd
    assert "StateChange" in bottle_rrd and "/tree/status/" in bottle_rrd
    assert "/mission/phase " in bottle_rrd and "/torques/legs " in bottle_rrd
    assert '"sag_bottle-s1-' in bottle_rrd  # the recording id: scenario, seed, hash


class FakeStream:
    """Collects ``log`` calls (entity, archetype) instead of writing a recording."""

    def __init__(self) -> None:
        self.logged: list[tuple[str, object]] = []

    def log(self, entity: str, archetype: object, static: bool = False) -> None:
        self.logged.append((entity, archetype))

    def set_time(self, timeline: str, duration: float) -> None:
        del timeline, duration


def test_the_base_path_grows_by_bounded_segments() -> None:
    from sag_app.sim.recorder import BASE_PATH, PATH_SEGMENT_PTS, RecordingSink
    from sag_app.sim.scene3d import BodyPoses

    fake = FakeStream()
    writer = RecordWriter.inline(fake)  # type: ignore[arg-type]
    sink = writer.sink(RecordingSink(writer, writer.sink(BodyPoses([])), 70))
    for k in range(3 * PATH_SEGMENT_PTS):
        sink._log_path(np.array([0.1 * k, 0.0, 0.5]))
    sizes = [len(a.strips.as_arrow_array().to_pylist()[0]) for _, a in fake.logged]  # type: ignore[attr-defined]
    assert max(sizes) <= PATH_SEGMENT_PTS + 1  # never the whole path again
    entities = [e for e, _ in fake.logged]
    assert entities[0] == f"{BASE_PATH}/0000" and entities[-1] == f"{BASE_PATH}/0002"
    last_of_first = fake.logged[PATH_SEGMENT_PTS - 1][1].strips.as_arrow_array().to_pylist()[0][-1]  # type: ignore[attr-defined]
    first_of_second = fake.logged[PATH_SEGMENT_PTS][1].strips.as_arrow_array().to_pylist()[0][0]  # type: ignore[attr-defined]
    assert last_of_first == first_of_second  # the segments join


def test_an_overlay_is_logged_only_with_the_image_of_its_detection() -> None:
    from types import SimpleNamespace

    from sag_app.sim.recorder import BBOX, MASK
    from sag_app.tasks.servo_signals import ServoFeed, ServoSignals

    fake = FakeStream()
    # an inline writer runs each job at once
    recorder = SimpleNamespace(on_image=[], writer=RecordWriter.inline(fake))  # type: ignore[arg-type]
    mask = np.zeros((48, 64), np.uint8)
    mask[10:20, 30:40] = 255
    det = SimpleNamespace(t=0.2, visible=True, bbox=(30, 10, 39, 19), mask=mask)
    signals = ServoSignals(recorder, ServoFeed(list, lambda: det))  # type: ignore[arg-type, return-value]
    assert recorder.on_image == [signals._log_overlay]
    signals._log_overlay(0.1)  # an image of another time: its detection is not this one
    assert fake.logged == []
    signals._log_overlay(0.2)
    assert [e for e, _ in fake.logged] == [BBOX, MASK]
    box = fake.logged[0][1]
    # inclusive pixels 30..39 x 10..19 cover [30, 40) x [10, 20) of the image plane
    assert box.half_sizes.as_arrow_array().to_pylist() == [[5.0, 5.0]]  # type: ignore[attr-defined]
    assert box.centers.as_arrow_array().to_pylist() == [[35.0, 15.0]]  # type: ignore[attr-defined]


CHUNK_LINE = re.compile(r"Chunk\(\S+\) with (\d+) rows \(.*?\) - (\S+) - data columns: \[(.*)\]")
GOLDEN_ROWS = Path(__file__).parent / "data" / "recording_bottle_short.json"
#: entities whose rows follow from the logging rates alone (not from what the robot did)
RATE_DRIVEN = ("/torques/", "/base/", "/estimate/", "/world/bodies/", "/world/contacts/",
               "/world/wrist", "/servo/wrist_velocity", "/camera/depth",
               "/world/camera/image/rgb")  # fmt: skip


def recording_rows(text: str) -> dict[str, list[object]]:
    """``[rows, sorted columns]`` per entity of the recording store in ``rrd print -v``'s text
    (chunks summed: how the rows are chunked does not matter)."""
    store = None
    rows: dict[str, int] = {}
    columns: dict[str, set[str]] = {}
    for line in text.splitlines():
        if line.strip() in ("Blueprint,", "Recording,"):
            store = line.strip()[:-1]
        m = CHUNK_LINE.match(line)
        if m and store == "Recording":
            rows[m[2]] = rows.get(m[2], 0) + int(m[1])
            columns.setdefault(m[2], set()).update(c.split("@", 1)[1] for c in m[3].split())
    return {e: [n, sorted(columns[e])] for e, n in rows.items()}


def test_the_batched_recording_has_the_rows_and_columns_of_one_log_per_row(
    bottle_run: tuple[str, str],
) -> None:
    """The same entities, columns and rows as when every row was its own ``rec.log`` (the
    golden table was printed from that recorder). A changed trajectory changes when the tree
    and the phases log: then only the entities logged at fixed rates are compared row for row.
    """
    golden = json.loads(GOLDEN_ROWS.read_text())
    now, before = recording_rows(bottle_run[0]), golden["entities"]
    assert {e: c for e, (_, c) in now.items()} == {e: c for e, (_, c) in before.items()}
    if bottle_run[1] == golden["state_hash"]:
        assert now == before
    else:
        rated = [e for e in before if e.startswith(RATE_DRIVEN)]
        assert rated and all(now[e][0] == before[e][0] for e in rated)


class FailAt(Handler):
    """Raises in ``after_step`` at a given tick (a crash in the middle of a run)."""

    def __init__(self, tick: int) -> None:
        self.tick = tick

    def after_step(self, sim: Simulation) -> None:
        if sim.tick == self.tick:
            raise RuntimeError("boom")


def test_a_run_that_fails_leaves_a_verified_recording_with_its_buffered_rows(
    tmp_path: Path,
) -> None:
    scenario = load_scenario("settle", ["sim.duration_s=1.0", "camera.enabled=false"])
    run = assemble(scenario, RunOptions(tmp_path, extra_handlers=(lambda ctx, parts: FailAt(355),)))
    with pytest.raises(SimulationError, match="boom"):
        SimRunner(run.sim, scenario.sim.duration_s).run()
    rrd = tmp_path / "run.rrd"
    exe = Path(sys.executable).parent / "rerun"
    subprocess.run([str(exe), "rrd", "verify", str(rrd)], check=True, capture_output=True)
    rows = recording_rows(rrd_print(rrd))
    # 100 Hz: ticks 10, 20, ..., 350, all still in the writer's buffers when the run failed
    assert rows["/torques/legs"][0] == 35 + 1  # and the static series names
    assert rows["/world/bodies/trunk"][0] == 35


def _process_writer(tmp_path: Path) -> RecordWriter:
    writer = RecordWriter(StreamSpec(tmp_path / "w.rrd", "test"))
    writer.start()
    return writer


def test_closing_a_stuck_writer_waits_a_bounded_time_and_says_so(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    writer = _process_writer(tmp_path)
    writer.submit(time.sleep, 30.0)
    start = time.perf_counter()
    with caplog.at_level(logging.ERROR):
        writer.close(2.0)
    assert time.perf_counter() - start < 10.0
    assert "did not finish within" in caplog.text


def test_a_failed_job_is_raised_at_close_after_the_later_jobs_ran(tmp_path: Path) -> None:
    writer = _process_writer(tmp_path)
    writer.submit(operator.truediv, 1, 0)
    writer.submit((tmp_path / "later").touch)
    with pytest.raises(RecordingError, match="ZeroDivisionError"):
        writer.close(30.0)
    assert (tmp_path / "later").exists()


def test_the_writer_process_writes_what_its_sinks_buffered(tmp_path: Path) -> None:
    writer = RecordWriter(StreamSpec(tmp_path / "w.rrd", "test"))
    rows = writer.rows("series/x", rr.Scalars)
    for k in range(5):  # before and after the start: both reach the file
        if k == 2:
            writer.start()
        writer.submit(functools.partial(rows.add, scalars=np.array([float(k)])), 0.01 * k)
    writer.close(30.0)
    assert writer.incomplete is None
    assert recording_rows(rrd_print(tmp_path / "w.rrd"))["/series/x"][0] == 5
