"""Does the coarse probe ever miss a blob the whole frame holds? ``python
benchmarks/check_probe.py [SCENARIO ...]`` (default: ten shipped missions).

Runs each scenario to its end with the vision worker inline. Wherever the worker probes a frame
(:meth:`VisionCore.probe_says_nothing`, on the frames its own rules pick), the probe's verdict
is recorded and the frame is rendered whole all the same, so the run is the one without the
probe; the verdict is then set beside the whole frame's detection. A miss is a frame whose probe
saw nothing while the whole frame held a blob (any status but ``no_blob``). Prints, per
scenario, the counts of (probe verdict, whole-frame status) and the misses; exits 1 if there is
one.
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
from sag_app.vision.detector import DetectionStatus  # noqa: E402
from sag_app.vision.worker import FrameResult, VisionCore, WorldSnapshot  # noqa: E402

MISSIONS = (
    "sag_bottle", "sag_low", "sag_behind", "thrown_bottle", "blue_decoy", "room_clutter",
    "shelf_box", "floor_can", "lost_object", "hidden_behind",
)  # fmt: skip


def check(name: str) -> tuple[collections.Counter[tuple[bool, str]], list[tuple[int, str, int]]]:
    """(verdict, status) counts and the misses (frame, status, blob area) of one run."""
    counts: collections.Counter[tuple[bool, str]] = collections.Counter()
    misses: list[tuple[int, str, int]] = []
    verdicts: list[bool] = []  # the probe's "nothing" of the frame being processed, if probed
    plain_probe, plain_process = VisionCore.probe_says_nothing, VisionCore.process

    def probe(core: VisionCore) -> bool:
        verdicts.append(plain_probe(core))
        return False  # render the whole frame all the same

    def process(core: VisionCore, snap: WorldSnapshot) -> FrameResult:
        verdicts.clear()
        result = plain_process(core, snap)
        if verdicts:
            may, status = not verdicts[0], result.detection.status
            counts[(may, status.value)] += 1
            if not may and status is not DetectionStatus.NO_BLOB:
                misses.append((snap.index, status.value, result.detection.area_px))
        return result

    VisionCore.probe_says_nothing = probe  # type: ignore[method-assign]
    VisionCore.process = process  # type: ignore[method-assign]
    try:
        scenario = load_scenario(name, ["camera.worker=inline", "camera.probe_render=true"])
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
        VisionCore.probe_says_nothing = plain_probe  # type: ignore[method-assign]
        VisionCore.process = plain_process  # type: ignore[method-assign]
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
