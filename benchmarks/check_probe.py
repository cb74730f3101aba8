"""Does the coarse probe ever miss a blob the whole frame holds? ``python
benchmarks/check_probe.py [SCENARIO ...]`` (default: ten shipped missions).

Runs each scenario to its end with the vision worker inline and ``camera.probe_render`` off,
so every frame is rendered as without the probe; on each frame the probe would settle (no
region of interest, no images or depth points wanted) it also renders the probe and records
its verdict beside the whole frame's detection. A miss is a frame whose probe saw nothing
while the whole frame held a blob (any status but ``no_blob``). Prints, per scenario, the
counts of (probe verdict, whole-frame status) and the misses; exits 1 if there is one.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import argparse  # noqa: E402
import collections  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
from pathlib import Path  # noqa: E402

from sag_app.app import RunOptions, assemble  # noqa: E402
from sag_app.scenario import load_scenario  # noqa: E402
from sag_app.vision import worker as worker_module  # noqa: E402
from sag_app.vision.detector import DetectionStatus  # noqa: E402
from sag_app.vision.worker import PROBE_FACTOR, FrameResult, VisionCore, WorldSnapshot  # noqa: E402

MISSIONS = (
    "sag_bottle", "sag_low", "sag_behind", "thrown_bottle", "blue_decoy", "room_clutter",
    "shelf_box", "floor_can", "lost_object", "hidden_behind",
)  # fmt: skip


def check(name: str) -> tuple[collections.Counter[tuple[bool, str]], list[tuple[int, str, int]]]:
    """(verdict, status) counts and the misses (frame, status, blob area) of one run."""
    counts: collections.Counter[tuple[bool, str]] = collections.Counter()
    misses: list[tuple[int, str, int]] = []
    plain = VisionCore.process

    def process(core: VisionCore, snap: WorldSnapshot) -> FrameResult:
        fresh = core._last_index == snap.index - 1
        tracked = fresh and core._last_bbox is not None
        sample = core._points_every > 0 and snap.index % core._points_every == 0
        result = plain(core, snap)
        if tracked or snap.images or sample:
            return result
        coarse = core._renderer.render_coarse(core._data, PROBE_FACTOR)
        if core._noise is not None:
            coarse = core._noise.mean_rgb(coarse)
        may = core._detector.may_show_target(coarse)
        status = result.detection.status
        counts[(may, status.value)] += 1
        if not may and status is not DetectionStatus.NO_BLOB:
            misses.append((snap.index, status.value, result.detection.area_px))
        return result

    worker_module.VisionCore.process = process  # type: ignore[method-assign]
    try:
        scenario = load_scenario(name, ["camera.worker=inline", "camera.probe_render=false"])
        with tempfile.TemporaryDirectory() as tmp:
            run = assemble(scenario, RunOptions(Path(tmp), record=False))
            sim = run.sim
            sim.open()
            try:
                for _ in range(round(scenario.sim.duration_s / sim.dt)):
                    sim.step()
                    if sim.finished:
                        break
            finally:
                sim.close()
    finally:
        worker_module.VisionCore.process = plain  # type: ignore[method-assign]
    return counts, misses


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenarios", nargs="*", default=list(MISSIONS))
    args = parser.parse_args()
    total = collections.Counter[str]()
    for name in args.scenarios:
        counts, misses = check(name)
        print(f"{name}: " + ", ".join(f"{'may' if v else 'none'}/{s} {n}"
                                      for (v, s), n in sorted(counts.items())))  # fmt: skip
        print(f"  misses: {len(misses)} {misses[:10]}")
        total["probes"] += sum(counts.values())
        total["settled"] += sum(n for (v, _), n in counts.items() if not v)
        total["with a blob"] += sum(n for (_, s), n in counts.items() if s != "no_blob")
        total["misses"] += len(misses)
    print("total: " + ", ".join(f"{k} {n}" for k, n in total.items()))
    sys.exit(1 if total["misses"] else 0)


if __name__ == "__main__":
    main()
