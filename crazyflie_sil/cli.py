"""``crazyflie-sil``: fly a plan (fast path or node graph), and the tools around a run.

A sequence plan (a ``sequence:`` key) flies in every mode; on ``--fast``, ``sweep`` and
``tune`` on the reference core (the compiled kernel does not fly them yet).

Exit codes: 0 the flight completed, 1 it ended crashed or timed out, 2 bad input (the
message names the field), 130 interrupted (SIGINT, Ctrl-C), 143 terminated (SIGTERM); an
interrupted flight's bag is closed and its ``summary.json`` written.
"""

from __future__ import annotations

import argparse
import contextlib
import datetime as _dt
import json
import os
import sys
from pathlib import Path

from crazyflie_sil.errors import ConfigError
from crazyflie_sil.flight.status import Status


def _default_run_dir(plan: str) -> Path:
    # Wall-clock time names the folder only; nothing in the loop reads it.
    stamp = _dt.datetime.now().strftime("%Y%m%d-%H%M%S")
    return Path("runs") / f"{stamp}_{Path(plan).stem}"


def _add_run_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--plan", default="A", help="A, B (report Tables 4-5) or a plan YAML path")
    p.add_argument("--profile", default="lab4", help="vehicle profile: lab4 (default), sysid, "
                   "or a params file")
    p.add_argument("--firmware", default=None, choices=None,
                   help="firmware variant 2021.06 or 2026.08 (default: the profile's)")
    p.add_argument("--seed", type=int, default=0, help="noise seed (recorded in the bag)")
    p.add_argument("--out", type=Path, default=None,
                   help="run directory (default runs/<date-time>_<plan>/); the bag is OUT/bag")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="NAME=VALUE",
                   help="override a parameter: vehicle.mass=0.03, posCtlPid.xKp=2.5, "
                   "sensing.rate_std_deg_s=0, ... (repeatable)")
    p.add_argument("--no-record", action="store_true", help="do not write a bag")
    p.add_argument("--no-report", action="store_true",
                   help="do not make the flight report (figures) after recording")


def _print_summary(result, out=None) -> None:
    out = out or sys.stdout
    ft = result.flight_time
    print(f"status: {result.status}" + (f" ({result.reason})" if result.reason else ""),
          file=out)
    if ft is not None and result.status == Status.COMPLETE:
        print(f"flight time: {ft:.3f} s", file=out)
    elif ft is not None:  # a flight time is the plan's, flown to its end; this one was not
        print(f"flight time: - (ended {result.status} {ft:.3f} s after the first setpoint)",
              file=out)
    else:
        print("flight time: -", file=out)
    for wp in result.waypoints:
        t = wp["time"]
        pos = ", ".join(f"{v:g}" for v in wp["position"])
        txt = f"{t:7.3f} s" if t is not None else "      - "
        print(f"  waypoint {wp['index']} [{pos}] hold {wp['hold']:g} s: {txt}"
              f"  (restarts {wp['restarts']})", file=out)
    if result.wall_time > 0:
        print(f"simulated {result.sim_time:.3f} s in {result.wall_time:.3f} s wall "
              f"({result.real_time_factor:.1f}x real time)", file=out)
    else:  # the flight loop never ran (a node died first)
        print(f"simulated {result.sim_time:.3f} s (the flight loop did not run)", file=out)
    log_dir = result.extra.get("log_dir") if result.status != Status.COMPLETE else None
    if log_dir:
        print(f"node logs: {log_dir}", file=out)
    if result.bag:
        print(f"bag: {result.bag}", file=out)


_OPTION_OF = {"real_time_factor": "--real-time-factor", "timeout_s": "--timeout",
              "executor": "--executor", "dds": "--dds"}
"""``launch.check_args``'s field names → the ``fly`` options that carry them."""


def _make_run_dir(run_dir: Path, bag: Path) -> None:
    """The run directory, or a one-line reason naming ``--out`` (exit 2) instead of a
    traceback: a file in the way, a path under a file, no permission, a read-only disk."""
    if bag.exists() or bag.is_symlink():
        raise ConfigError("--out", f"{bag} already exists; choose another run directory")
    try:
        run_dir.mkdir(parents=True, exist_ok=True)
        probe = run_dir / ".crazyflie_sil_write_test"
        probe.touch()
        probe.unlink()
    except FileExistsError as exc:
        raise ConfigError("--out", f"{run_dir} is a file, not a directory") from exc
    except NotADirectoryError as exc:
        raise ConfigError("--out", f"{run_dir}: a part of the path is a file") from exc
    except OSError as exc:
        raise ConfigError("--out", f"cannot write to {run_dir}: {exc.strerror or exc}") from exc


def cmd_fly(args: argparse.Namespace) -> int:
    from crazyflie_sil.config import load_config, parse_overrides
    from crazyflie_sil.flight.plan import load_plan
    from crazyflie_sil.launch import check_args

    try:  # the graph's arguments, checked in every mode (--fast refuses what it refuses)
        check_args("inprocess" if args.inprocess else "multiprocess", args.executor, args.dds,
                   args.real_time_factor, args.timeout, "cf1")
    except ConfigError as exc:  # named as the user typed them
        raise ConfigError(_OPTION_OF.get(exc.field, exc.field), exc.problem) from exc
    overrides = parse_overrides(args.overrides)
    # the plan's bounds check needs the vehicle's crash box: load the profile first
    base = load_config(args.profile, args.firmware, args.seed,
                       {k: v for k, v in overrides.items() if k.startswith("vehicle.")})
    plan = load_plan(args.plan, base.vehicle.bbox_xy, base.vehicle.bbox_z)
    cfg = load_config(args.profile, args.firmware, args.seed, overrides, plan.gains)
    run_dir = args.out or _default_run_dir(args.plan)
    bag = None if args.no_record else run_dir / "bag"
    if bag is not None:
        _make_run_dir(run_dir, bag)
    if args.fast:
        from crazyflie_sil.interrupts import Interrupted, catch_interrupts
        from crazyflie_sil.sim.fast import run_fast

        with catch_interrupts(exiting=True):  # a signal closes the bag; later ones wait
            try:
                result = run_fast(cfg, plan, bag, record=not args.no_record,
                                  engine=args.engine)
            except Interrupted as exc:
                if exc.result is None:  # before the flight began: nothing to summarise
                    print(f"crazyflie-sil: interrupted ({exc.signame}) before the flight",
                          file=sys.stderr)
                    return exc.exit_code
                result = exc.result
            return _finish(args, run_dir, bag, result)
    else:
        from crazyflie_sil.domains import check_domain, claim_domain
        from crazyflie_sil.launch import run_graph

        with contextlib.ExitStack() as stack:
            if args.domain is not None:
                try:
                    domain = check_domain(args.domain)
                except ValueError as exc:
                    raise ConfigError("--domain", str(exc).split(": ", 1)[1]) from exc
                print(f"node graph on ROS domain {domain} (--domain)")
            else:
                domain = stack.enter_context(claim_domain())
                print(f"node graph on ROS domain {domain}, this run's own "
                      f"(attach your nodes with ROS_DOMAIN_ID={domain})")
            result = run_graph(cfg, plan, bag,
                               mode="inprocess" if args.inprocess else "multiprocess",
                               real_time_factor=args.real_time_factor, executor=args.executor,
                               dds=args.dds, timeout_s=args.timeout, domain_id=domain)
    return _finish(args, run_dir, bag, result)


def _finish(args: argparse.Namespace, run_dir: Path, bag: Path | None, result) -> int:
    """Print the summary, write ``summary.json`` and the report; the exit code (CLI doc)."""
    from crazyflie_sil.interrupts import exit_code_for

    _print_summary(result)
    interrupted = result.status == Status.INTERRUPTED
    if bag is not None:
        (run_dir / "summary.json").write_text(json.dumps(result.to_dict(), indent=2) + "\n")
        if not args.no_report and not interrupted:
            from crazyflie_sil.analysis.report import make_report

            metrics = make_report(bag, None, run_dir / "report")
            print(f"report: {run_dir / 'report'} ({len(metrics['figures'])} figures, "
                  f"summary.json; `crazyflie-sil report {bag}` to redo it)")
    if interrupted:
        return exit_code_for(result.reason)
    return 0 if result.status == Status.COMPLETE else 1


def cmd_salvage(args: argparse.Namespace) -> int:
    from crazyflie_sil.bag.salvage import SalvageError, salvage

    try:
        rep = salvage(args.bag, args.out)
    except (SalvageError, FileNotFoundError) as exc:
        text = str(exc)
        if text.startswith("--out: "):
            raise ConfigError("--out", text[len("--out: "):]) from exc
        raise ConfigError("BAG", text) from exc
    if rep.intact:
        print(f"{rep.output}: intact, nothing to salvage ({rep.messages} messages)")
    else:
        print(f"{rep.output}: recovered {rep.messages} messages in {rep.chunks} chunks, "
              f"dropped {rep.dropped_bytes} bytes at the end"
              + (f" ({rep.problem})" if rep.problem else ""))
    for topic, n in sorted(rep.counts.items()):
        print(f"  {topic}: {n}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    from crazyflie_sil.batch import ENGINES

    parser = argparse.ArgumentParser(prog="crazyflie-sil", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    fly = sub.add_parser("fly", help="fly a flight plan and record it")
    _add_run_args(fly)
    how = fly.add_mutually_exclusive_group()
    how.add_argument("--fast", action="store_true",
                     help="the in-process fast path (no ROS): the compiled kernel")
    fly.add_argument("--engine", default="auto", choices=ENGINES,
                     help="with --fast: the compiled kernel (auto: when usable here) or the "
                     "pure-Python loop over the reference core")
    how.add_argument("--inprocess", action="store_true",
                     help="the five ROS nodes in this process on one executor "
                     "(default: five processes)")
    fly.add_argument("--real-time-factor", type=float, default=0.0, metavar="R",
                     help="pace the plant: 0 = as fast as possible (default), 1 = wall clock")
    fly.add_argument("--executor", choices=("events", "single"), default="events",
                     help="rclpy executor of the nodes (default: the EventsExecutor)")
    fly.add_argument("--dds", choices=("local", "system"), default="local",
                     help="local (default): the shipped Fast DDS profile, loopback and shared "
                     "memory only; system: leave the DDS environment to the user")
    fly.add_argument("--domain", type=int, default=None, metavar="ID",
                     help="ROS domain of the node graph (default: a free one of its own, so "
                     "that runs on one machine never see each other; give an id to join a "
                     "graph on purpose)")
    fly.add_argument("--timeout", type=float, default=10.0, metavar="S",
                     help="wall-clock seconds without an expected message before the run ends "
                     "naming the missing topic (default 10)")
    fly.set_defaults(func=cmd_fly)
    from crazyflie_sil.analysis.report import add_report_parser

    add_report_parser(sub)
    from crazyflie_sil.tuning import add_sweep_parser, add_tune_parser

    add_sweep_parser(sub)
    add_tune_parser(sub)
    salvage = sub.add_parser("salvage", help="recover a bag whose writer was killed (SIGKILL)")
    salvage.add_argument("bag", type=Path, metavar="DIR", help="the bag directory or its .mcap")
    salvage.add_argument("--out", type=Path, default=None,
                         help="write the recovered bag here (default: repair in place)")
    salvage.set_defaults(func=cmd_salvage)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except ConfigError as exc:
        print(f"crazyflie-sil: error: {exc}", file=sys.stderr)
        return 2
    except RuntimeError as exc:
        from crazyflie_sil.launch import GraphError

        if not isinstance(exc, GraphError):
            raise
        print(f"crazyflie-sil: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:
        from crazyflie_sil.interrupts import Interrupted

        print("crazyflie-sil: interrupted", file=sys.stderr)
        return exc.exit_code if isinstance(exc, Interrupted) else 130
    except BrokenPipeError:  # e.g. `crazyflie-sil report … | head -1`: the reader left
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # no second error when Python flushes stdout
        print("crazyflie-sil: error: stdout: the reading end closed early (broken pipe)",
              file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
