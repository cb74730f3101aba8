"""The ``sag`` command line: list, run and replay scenarios, draw the behaviour tree.

Exit codes: 0 success, 1 a run whose verification failed (replay hash mismatch), 2 bad input
(unknown scenario, bad key or value, bad tree), 3 the simulation itself failed.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from sag_app.errors import SagError, SimulationError

if TYPE_CHECKING:
    from sag_app.app import ExtraHandler

log = logging.getLogger("sag")


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="sag", description=__doc__.splitlines()[0])
    parser.add_argument("-v", "--verbose", action="store_true", help="debug logging")
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("list", help="list the scenarios with a one-line description")
    common = argparse.ArgumentParser(add_help=False)  # what run and bench share
    common.add_argument("scenario", help="a name from scenarios/ or a path to a TOML file")
    common.add_argument(
        "--duration", type=float, help="simulated seconds (overrides sim.duration_s)"
    )
    common.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a scenario key, e.g. --set sim.duration_s=3 (repeatable)",
    )
    run = sub.add_parser(
        "run", parents=[common], help="run a scenario headless (lockstep) or in real time"
    )
    run.add_argument("--seed", type=int, help="random seed (overrides seed)")
    run.add_argument("--realtime", action="store_true", help="pace to the wall clock")
    run.add_argument("--out", type=Path, help="output directory (default runs/<scenario>)")
    run.add_argument("--no-record", action="store_true", help="do not write run.rrd")
    run.add_argument("--video", action="store_true", help="write video.mp4 and snapshots.png")
    run.add_argument("--viewer", action="store_true", help="watch in MuJoCo's viewer (realtime)")
    run.add_argument("--rerun", action="store_true", help="stream to a spawned rerun viewer")
    bench = sub.add_parser(
        "bench", parents=[common], help="Monte-Carlo runs of a scenario over seeds and values"
    )
    bench.add_argument("--runs", type=int, default=8, help="number of runs (default 8)")
    bench.add_argument("--seed0", type=int, default=0, help="seed of run 0 and of the sampling")
    bench.add_argument(
        "--vary",
        action="append",
        default=[],
        metavar="KEY=LO:HI",
        help="draw a key uniformly per run, e.g. world.robot_yaw=-0.5:0.5 (repeatable)",
    )
    bench.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="worker processes")
    bench.add_argument("--out", type=Path, help="output directory (default runs/bench_<scenario>)")
    replay = sub.add_parser("replay", help="re-run a recorded run and verify its state hash")
    replay.add_argument("run_dir", type=Path, help="directory written by 'sag run'")
    replay.add_argument("--out", type=Path, help="where to write the replay's outputs")
    replay.add_argument("--record", action="store_true", help="re-emit the rerun recording")
    replay.add_argument("--video", action="store_true", help="write video.mp4 of the run")
    tree = sub.add_parser("tree", help="draw a behaviour tree")
    tree.add_argument("tree", nargs="?", type=Path, help="XML file (default trees/sag.xml)")
    tree.add_argument(
        "--format",
        default="unicode",
        choices=["ascii", "unicode", "dot", "svg", "png", "btcpp-model"],
    )
    tree.add_argument("-o", "--output", type=Path, help="write to a file instead of stdout")
    tree.add_argument(
        "--check",
        nargs="*",
        type=Path,
        metavar="TREE",
        help="load each file in sag and in BehaviorTree.CPP 4; exit 2 if one rejects it",
    )
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Parse the command line and run the command (what ``sag`` runs)."""
    args = _parser().parse_args(argv)
    logging.basicConfig(
        level=logging.DEBUG if args.verbose else logging.INFO,
        format="%(levelname)s %(name)s: %(message)s",
    )
    try:
        return int(_dispatch(args))
    except SimulationError as exc:  # with the traceback of its cause
        log.error("%s", exc, exc_info=exc.__cause__ or exc)
        return exc.exit_code
    except SagError as exc:  # bad input (ConfigError, ModelError, ...)
        print(f"sag: error: {exc}", file=sys.stderr)
        return exc.exit_code


def _dispatch(args: argparse.Namespace) -> int:
    if args.command == "list":
        return _cmd_list()
    if args.command == "run":
        return _cmd_run(args)
    if args.command == "replay":
        return _cmd_replay(args)
    if args.command == "bench":
        return _cmd_bench(args)
    return _cmd_tree(args)


def _overrides(args: argparse.Namespace) -> list[str]:
    """The ``--set`` overrides, then ``--duration`` as one."""
    overrides = list(args.overrides)
    if args.duration is not None:
        overrides.append(f"sim.duration_s={args.duration}")
    return overrides


def _cmd_list() -> int:
    from sag_app.scenario import load_scenario, scenario_names

    for name in scenario_names():
        print(f"{name:<20} {load_scenario(name).description}")
    return 0


def _cmd_run(args: argparse.Namespace) -> int:
    from sag_app.app import RunOptions, run_scenario
    from sag_app.progress import make_progress
    from sag_app.scenario import load_scenario

    overrides = _overrides(args)
    if args.seed is not None:
        overrides.append(f"seed={args.seed}")
    if args.realtime or args.viewer:
        overrides.append("sim.realtime=true")
    if args.rerun:
        from sag_app.sim.live_viewer import require_display

        require_display("--rerun")
    scenario = load_scenario(args.scenario, overrides)
    out = args.out or Path("runs") / scenario.name
    progress = make_progress(scenario.sim.duration_s, sys.stderr)
    options = RunOptions(
        out,
        record=not args.no_record,
        overrides=tuple(overrides),
        progress=progress,
        rerun_viewer=args.rerun,
        extra_handlers=(progress.attach, *extra_outputs(video=args.video, viewer=args.viewer)),
    )
    try:
        metrics = run_scenario(scenario, options)
    finally:
        progress.close()
    _print_summary(metrics, out)
    return 0


def _cmd_bench(args: argparse.Namespace) -> int:
    from sag_app.bench import parse_variation, plan_runs, run_bench
    from sag_app.scenario import load_scenario

    fixed = _overrides(args)
    variations = [parse_variation(v) for v in args.vary]
    plan = plan_runs(args.runs, args.seed0, variations, fixed)
    name = load_scenario(args.scenario, plan[0]).name
    out = args.out or Path("runs") / f"bench_{name}"

    def report(i: int, result: dict[str, object]) -> None:
        varied = " ".join(plan[i][len(fixed) :])
        print(f"run {i:3d}  success={result.get('success')!s:5}  "
              f"time_to_grasp_s={result.get('time_to_grasp_s')}  {varied}", flush=True)  # fmt: skip

    summary = run_bench(args.scenario, plan, out, args.jobs, report)
    print(json.dumps(summary["stats"], indent=2))
    print(f"outputs in {out}/ (bench.json, run_NNN/)")
    return 0


def _cmd_replay(args: argparse.Namespace) -> int:
    from sag_app.replay import replay_run

    extras = extra_outputs(video=args.video, viewer=False)
    out = args.out or Path(tempfile.mkdtemp(prefix="sag-replay-"))
    ok, metrics, expected = replay_run(args.run_dir, out, record=args.record, extras=extras)
    if args.video and args.out is None:  # the run's own files stay untouched; the video joins
        keep_video(out, args.run_dir)
    status = "identical" if ok else "MISMATCH"
    print(f"replay {status}: state_hash {metrics['state_hash']} (recorded {expected})")
    return 0 if ok else 1


def _cmd_tree(args: argparse.Namespace) -> int:
    from sag_app.tree.render import DEFAULT_TREE, default_registry, tree_command

    if args.check is not None:
        from sag_app.tree.check import check_command

        return check_command(args.check or [args.tree or DEFAULT_TREE], default_registry())

    return int(tree_command(args.tree, args.format, args.output))


def keep_video(src: Path, run_dir: Path) -> None:
    """Move the replay's ``video.mp4`` and ``snapshots.png`` into the run directory."""
    from sag_app.outputs import SNAPSHOTS, VIDEO

    for name in (VIDEO, SNAPSHOTS):
        if (src / name).exists():
            (src / name).replace(run_dir / name)
            print(f"wrote {run_dir / name}")


def extra_outputs(*, video: bool, viewer: bool) -> tuple[ExtraHandler, ...]:
    """The handlers of ``--video`` and ``--viewer`` (the viewer checks for a display first)."""
    from sag_app import outputs
    from sag_app.sim.live_viewer import require_display

    if viewer:
        require_display()
    chosen = [(video, outputs.video_writer), (viewer, outputs.live_viewer)]
    return tuple(factory for wanted, factory in chosen if wanted)


def _print_summary(metrics: dict[str, object], out: Path) -> None:
    snapshot = metrics.get("tree_snapshot")
    if isinstance(snapshot, str):
        print(snapshot)
    keys = ("scenario", "sim_time_s", "rtf", "fell", "success", "time_to_grasp_s", "state_hash")
    print(json.dumps({k: metrics.get(k) for k in keys if k in metrics}, indent=2))
    print(f"outputs in {out}/")


if __name__ == "__main__":
    sys.exit(main())
