"""The ``sag`` command line: list, run, bench and replay scenarios, report, draw the tree.

Exit codes: 0 success, 1 a run whose verification failed (replay hash mismatch, or a record
that does not match its fingerprints), 2 bad input (unknown scenario, bad key or value, bad tree,
unwritable output), 3 the simulation failed or diverged, or an internal error (traceback logged),
130 / 143 stopped by SIGINT / SIGTERM (outputs written, ``interrupted: true``), 141 standard
output closed early (``sag list | head``).
"""

from __future__ import annotations

import argparse
import atexit
import contextlib
import json
import logging
import math
import os
import signal
import sys
from collections.abc import Iterator, Sequence
from pathlib import Path
from types import FrameType
from typing import TYPE_CHECKING, Any

from sag_app.errors import ConfigError, SagError, SimulationError, is_environmental
from sag_app.signals import handled
from sag_app.version import __version__

if TYPE_CHECKING:
    from sag_app.app import ExtraHandler

EXIT_SIMULATION = SimulationError.exit_code
EXIT_BROKEN_PIPE = 128 + signal.SIGPIPE

log = logging.getLogger("sag")


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="sag", description=__doc__.splitlines()[0])
    parser.add_argument("-v", "--verbose", action="store_true", help="debug logging")
    parser.add_argument("--version", action="version", version=f"sag {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("list", help="list the scenarios with a one-line description")
    comp = sub.add_parser(
        "compile", help="compile the hot path's kernels into numba's cache (the install line)"
    )
    comp.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="parallel runs")
    common = argparse.ArgumentParser(add_help=False)  # the scenario options of run
    common.add_argument("scenario", help="a name from scenarios/ or a path to a TOML file")
    _add_overrides(common)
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
    _add_bench_parser(sub)
    _add_report_parser(sub)
    _add_ablation_parser(sub)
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


def _add_overrides(parser: argparse.ArgumentParser) -> None:
    """``--duration`` and ``--set``: the scenario keys a run (or each run of a bench) overrides."""
    parser.add_argument(
        "--duration", type=_finite_float, help="simulated seconds (overrides sim.duration_s)"
    )
    parser.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a scenario key, e.g. --set sim.duration_s=3 (repeatable)",
    )


def _add_bench_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    bench = sub.add_parser("bench", help="Monte-Carlo runs of a scenario over seeds and values")
    bench.add_argument(
        "scenario", nargs="?", help="a scenario name or TOML path (default: the sweep's)"
    )
    bench.add_argument("--sweep", type=Path, help="a sweep file (benchmarks/sweeps/NAME.toml)")
    _add_overrides(bench)
    bench.add_argument("--runs", type=int, help="number of runs (default: the sweep's, else 8)")
    bench.add_argument("--seed0", type=int, help="seed of run 0 and of the sampling (default 0)")
    bench.add_argument(
        "--vary",
        action="append",
        default=[],
        metavar="KEY=LO:HI",
        help="draw a key uniformly per run, e.g. world.robot_yaw=-0.5:0.5 (repeatable)",
    )
    bench.add_argument("--out", type=Path, help="output directory (default runs/bench_<scenario>)")
    _add_executor(bench)
    bench.add_argument("--resume", action="store_true", help="keep the runs OUT already has")


def _add_executor(parser: argparse.ArgumentParser) -> None:
    """``--jobs``, ``--executor`` and ``--address``: where the runs of a bench or ablation go."""
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="parallel runs")
    parser.add_argument(
        "--executor",
        choices=["pool", "ray"],
        default="pool",
        help="local process pool, or Ray (pip install -e '.[ray]')",
    )
    parser.add_argument("--address", help="Ray cluster address (default: start a local Ray)")


def _add_ablation_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    ablation = sub.add_parser(
        "ablation", help="the paper's laws against our additions: runs, then docs/ablation.md"
    )
    ablation.add_argument(
        "--out",
        type=Path,
        default=Path("runs/ablation"),
        help="the cells' bench directories (default runs/ablation)",
    )
    ablation.add_argument("--doc", type=Path, help="the Markdown (default OUT/ablation.md)")
    ablation.add_argument("--quick", action="store_true", help="one or two runs per cell")
    ablation.add_argument("--doc-only", action="store_true", help="write the doc, run nothing")
    ablation.add_argument(
        "--experiment", action="append", metavar="NAME", help="only these experiments (repeatable)"
    )
    ablation.add_argument(
        "--config",
        action="append",
        metavar="KEY",
        help="only these configurations: a, b, c, d, a_damped, ... (repeatable)",
    )
    ablation.add_argument(
        "--no-diagnosis",
        action="store_true",
        help="skip the one-key changes of (a) in servo_disturbance",
    )
    _add_executor(ablation)


def _add_report_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    report = sub.add_parser("report", help="Markdown report and plots of one or two benches")
    report.add_argument(
        "bench_dirs",
        nargs="+",
        type=Path,
        metavar="DIR",
        help="a directory written by 'sag bench'; two: a comparison",
    )
    report.add_argument("--out", type=Path, help="report file (default DIR/report.md)")
    report.add_argument("--no-plots", action="store_true", help="the Markdown only")


def _finite_float(text: str) -> float:
    """An argparse type: a finite float (``nan`` and ``inf`` are refused, exit 2)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return value


class _Terminated(BaseException):
    """SIGTERM outside the simulation (loading, assembling, publishing): unwind, exit 143."""


def main(argv: Sequence[str] | None = None) -> int:
    """Parse the command line and run the command (the exit code)."""
    return _main(argv)


def entry() -> None:
    """What the ``sag`` executable runs: :func:`main`, then a prompt exit.

    Once the command is done (its outputs written and closed, its worker processes ended) the
    process runs the exit hooks (``atexit``: logging, multiprocessing) and ends, skipping the
    interpreter's teardown of every module and object, which took ~0.5 s after a run
    (numba, LLVM, pinocchio, MuJoCo; measured).
    """
    code = main()
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(OSError):  # a closed reader: nothing more to say
            stream.flush()
    atexit._run_exitfuncs()
    os._exit(code)


def _main(argv: Sequence[str] | None) -> int:
    args = _parser().parse_args(argv)
    logging.basicConfig(
        level=logging.DEBUG if args.verbose else logging.INFO,
        format="%(levelname)s %(name)s: %(message)s",
    )
    try:
        with _sigterm_unwinds():
            return int(_dispatch(args))
    except SimulationError as exc:  # with the traceback of its cause, unless the machine's fault
        quiet = is_environmental(exc)
        log.error("%s", exc, exc_info=None if quiet else exc.__cause__ or exc)
        return exc.exit_code
    except SagError as exc:  # bad input (ConfigError, ModelError, ...)
        print(f"sag: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except BrokenPipeError:
        return _quiet_broken_pipe()
    except KeyboardInterrupt:
        log.warning("interrupted (SIGINT) outside the simulation")
        return 128 + signal.SIGINT
    except _Terminated:
        log.warning("terminated (SIGTERM) outside the simulation")
        return 128 + signal.SIGTERM
    except Exception:  # an internal error: never a bare traceback
        log.exception("internal error (please report it with this traceback)")
        return EXIT_SIMULATION


@contextlib.contextmanager
def _sigterm_unwinds() -> Iterator[None]:
    """SIGTERM raises :class:`_Terminated` (so staging directories are removed on the way)."""

    def terminate(signum: int, frame: FrameType | None) -> None:
        del signum, frame
        raise _Terminated

    with handled((signal.SIGTERM,), terminate):
        yield


def _quiet_broken_pipe() -> int:
    """Standard output was closed by its reader: stop quietly, as a SIGPIPE'd tool would."""
    with contextlib.suppress(OSError):  # Python would report the failing flush at exit
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    return EXIT_BROKEN_PIPE


def _dispatch(args: argparse.Namespace) -> int:
    if args.command == "list":
        return _cmd_list()
    if args.command == "compile":
        return _cmd_compile(args)
    if args.command == "run":
        return _cmd_run(args)
    if args.command == "replay":
        return _cmd_replay(args)
    if args.command == "bench":
        return _cmd_bench(args)
    if args.command == "report":
        return _cmd_report(args)
    if args.command == "ablation":
        return _cmd_ablation(args)
    return _cmd_tree(args)


def _overrides(args: argparse.Namespace) -> list[str]:
    """The ``--set`` overrides, then ``--duration`` as one."""
    overrides = list(args.overrides)
    if args.duration is not None:
        overrides.append(f"sim.duration_s={args.duration}")
    return overrides


def _cmd_compile(args: argparse.Namespace) -> int:
    from sag_app.precompile import precompile

    report = precompile(args.jobs)
    print(f"numba's cache filled: {len(report.kernels)} kernels, in {report.wall_s:.1f} s")
    return 0


def _cmd_list() -> int:
    from sag_app.scenario import load_scenario, scenario_names

    names = scenario_names()
    width = max((len(n) for n in names), default=0)
    for name in names:
        print(f"{name:<{width}} {load_scenario(name).description}")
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
    return _run_exit_code(metrics)


def _run_exit_code(metrics: dict[str, Any]) -> int:
    """0, or 3 for a diverged simulation, or 128 + the signal that stopped the run."""
    if metrics.get("diverged"):  # logged by the monitor, printed in the summary
        return EXIT_SIMULATION
    stop = metrics.get("stop_signal")
    if isinstance(stop, str):
        return 128 + int(signal.Signals[stop])
    return 0


def _cmd_bench(args: argparse.Namespace) -> int:
    from sag_app.scenario import load_scenario

    scenario, plan, n_fixed = _bench_plan(args)
    out = args.out or Path("runs") / f"bench_{load_scenario(scenario, plan[0].overrides).name}"
    try:
        summary = _run_bench(args, scenario, plan, out, n_fixed)
    except KeyboardInterrupt:
        print(f"interrupted: the finished runs are in {out}/runs.jsonl; add --resume to go on")
        return 130
    print(json.dumps(summary["stats"], indent=2))
    print(f"outputs in {out}/ (bench.json, runs.jsonl, run_NNN/); 'sag report {out}' summarises")
    return 0


def _run_bench(
    args: argparse.Namespace, scenario: str, plan: list[Any], out: Path, n_fixed: int
) -> dict[str, Any]:
    from sag_app.evaluation.bench import run_bench
    from sag_app.evaluation.executors import ExecutorKind

    return run_bench(
        scenario,
        plan,
        out,
        args.jobs,
        executor=ExecutorKind(args.executor),
        address=args.address,
        resume=args.resume,
        report=lambda row: print(_bench_row_line(row, n_fixed), flush=True),
    )


def _bench_plan(args: argparse.Namespace) -> tuple[str, list[Any], int]:
    """The scenario, the planned runs and the number of fixed overrides of ``sag bench``.

    The command line's scenario, ``--runs`` and ``--seed0`` win over the sweep file's; its
    ``--set`` and ``--vary`` come after the sweep's.
    """
    from sag_app.evaluation.bench import Sampler, parse_variation, plan_runs
    from sag_app.evaluation.sweep import Sweep, load_sweep

    sweep = load_sweep(args.sweep) if args.sweep else Sweep(args.scenario or "", 8, 0, (), ())
    scenario = args.scenario or sweep.scenario
    if not scenario:
        raise ConfigError("sag bench: give a scenario, or a --sweep file that names one")
    fixed = [*sweep.overrides, *_overrides(args)]
    samplers: list[Sampler] = [*sweep.samplers, *(parse_variation(v) for v in args.vary)]
    runs = args.runs if args.runs is not None else sweep.runs
    seed0 = args.seed0 if args.seed0 is not None else sweep.seed0
    return scenario, plan_runs(runs, seed0, samplers, fixed), len(fixed)


def _bench_row_line(row: dict[str, Any], n_fixed: int) -> str:
    """One finished run as a line: its outcome and its seed and sampled overrides."""
    varied = " ".join(row["overrides"][n_fixed:])
    if "error" in row:
        return f"run {row['run']:3d}  {row.get('error_kind')} error: {row['error']}  {varied}"
    outcome = f"success={row.get('success')!s:5}"
    if "failure" in row:  # the mission's failure category, when it reports one
        outcome += f"  failure={row['failure']}"
    return f"run {row['run']:3d}  {outcome}  time_to_grasp_s={row.get('time_to_grasp_s')}  {varied}"


def _cmd_report(args: argparse.Namespace) -> int:
    from sag_app.evaluation.report import write_report

    path = write_report(args.bench_dirs, args.out, plots=not args.no_plots)
    print(path.read_text(), end="")
    print(f"report in {path}")
    return 0


def _cmd_ablation(args: argparse.Namespace) -> int:
    from sag_app.evaluation.ablation import plan_cells, run_ablation
    from sag_app.evaluation.ablation_doc import ablation_markdown
    from sag_app.evaluation.executors import ExecutorKind

    cells = plan_cells(args.out, args.quick, args.experiment, args.config, not args.no_diagnosis)
    if not args.doc_only:

        def line(cell: Any, row: dict[str, Any]) -> None:
            name = f"{cell.experiment.name}/{cell.config.key}"
            print(f"{name:<32} {_bench_row_line(row, len(cell.config.overrides))}", flush=True)

        try:
            run_ablation(cells, args.jobs, executor=ExecutorKind(args.executor),
                         address=args.address, report=line)  # fmt: skip
        except KeyboardInterrupt:
            print(f"interrupted: the finished runs are in {args.out}; run again to go on")
            return 130
    doc = args.doc or args.out / "ablation.md"
    doc.parent.mkdir(parents=True, exist_ok=True)
    doc.write_text(ablation_markdown(cells, str(args.out)))
    print(f"ablation written to {doc}")
    return 0


def _cmd_replay(args: argparse.Namespace) -> int:
    from sag_app.evaluation.replay import replay_run

    extras = extra_outputs(video=args.video, viewer=False)
    keep_in = args.run_dir if args.video and args.out is None else None  # the video joins
    ok, metrics, expected = replay_run(
        args.run_dir, args.out, record=args.record, extras=extras, keep_in=keep_in
    )
    if metrics.get("interrupted"):
        print(f"replay interrupted at t = {metrics['sim_time_s']} s: not verified")
        return _run_exit_code(metrics) or 128 + signal.SIGINT
    status = "identical" if ok else "MISMATCH"
    print(f"replay {status}: state_hash {metrics['state_hash']} (recorded {expected})")
    if metrics.get("diverged"):
        return _run_exit_code(metrics)
    return 0 if ok else 1


def _cmd_tree(args: argparse.Namespace) -> int:
    from sag_app.mission.leaf_registry import build_registry
    from sag_app.tree.render import DEFAULT_TREE, tree_command

    if args.check is not None:
        from sag_app.tree.check import check_command

        return check_command(args.check or [args.tree or DEFAULT_TREE], build_registry())

    out = args.output
    if out is not None and (out.is_dir() or not out.parent.is_dir()):
        raise ConfigError(f"-o {out}: {'a directory' if out.is_dir() else 'no directory'} there")
    try:
        return int(tree_command(args.tree, args.format, out, registry=build_registry()))
    except OSError as exc:  # reading the tree is a TreeError already: this is the output
        raise ConfigError(f"-o {out}: cannot write ({exc.strerror})") from None


def extra_outputs(*, video: bool, viewer: bool) -> tuple[ExtraHandler, ...]:
    """The handlers of ``--video`` and ``--viewer`` (the viewer checks for a display first)."""
    from sag_app import extra_outputs as outputs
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
    summary = {k: metrics.get(k) for k in keys if k in metrics}
    for flag in ("interrupted", "diverged"):  # loud when set
        if metrics.get(flag):
            summary[flag] = True
    if metrics.get("qp_failures"):
        summary["qp_failures"] = metrics["qp_failures"]
    print(json.dumps(summary, indent=2))
    if metrics.get("diverged"):
        print(f"DIVERGED: the simulation blew up at t = {metrics.get('sim_time_s')} s")
    if metrics.get("qp_failures"):
        print(f"warning: the ground-force QP failed {metrics['qp_failures']} times")
    if metrics.get("interrupted"):
        print(f"interrupted by {metrics.get('stop_signal') or 'a stop'}: the run is incomplete")
    print(f"outputs in {out}/")


if __name__ == "__main__":
    entry()
