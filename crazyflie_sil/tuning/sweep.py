"""``crazyflie-sil sweep``: fly a grid (or a random sample) of firmware gains, in batches.

Why a sweep next to the optimiser: it shows the landscape — where plan A stops completing,
how flat the optimum is, how much the noise seed matters — which a single optimum hides.

Output in ``--out DIR``:

* ``sweep.csv`` — one row per flight: the swept gains, seed, status, flight time, overshoot
  past each waypoint and the largest, max tilt, hold restarts, crash reason;
* ``points.csv`` — one row per gain point: the robust cost over the seeds (worst flight
  time; ``FAIL_COST`` and up if a seed failed), completed seeds, mean flight time;
* ``sweep.png`` — heat map of the cost over a 2-parameter grid, otherwise a scatter;

A sequence plan's cost is its tracking RMS (m) instead of its flight time (fixed by its
steps), and sweep.csv has its ``tracking_rms_m`` and ``tracking_max_m``; its flights fly on
the compiled kernel as a waypoint plan's do (the reference core, one process per core, where
the kernel is not usable).

* ``best_<i>/bag`` — the best few points re-flown with ``run_fast`` on the first seed and
  recorded (their summaries are checked against the batch's: they must be equal).
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from crazyflie_sil.batch import run_batch
from crazyflie_sil.errors import ConfigError
from crazyflie_sil.flight.sequence import SequencePlan
from crazyflie_sil.interrupts import Interrupted, catch_interrupts, check

from .common import (
    SUMMARY_KEYS,
    add_common_args,
    estimate_text,
    load_setup,
    record_flight,
    run_dir,
    write_json,
)
from .objective import FAIL_COST, CandidateScore, cost_name, score
from .progress import ProgressBar
from .spec import (
    GridSpec,
    check_flight_count,
    count_seeds,
    grid_points,
    parse_grid,
    parse_seeds,
    random_points,
)

__all__ = ["add_sweep_parser", "cmd_sweep", "plot_sweep"]

BATCH_FLIGHTS = 2048
"""Flights per batch: bounds memory (the noise buffers grow with the batch)."""


def add_sweep_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register ``sweep`` on a ``parser.add_subparsers()`` object (handler → exit code)."""
    p = subparsers.add_parser(
        "sweep", help="fly a grid or random sample of firmware gains (batch fast path)",
        description="Fly every combination of the --grid values (or --random K points in "
        "their box) over the noise --seeds, write sweep.csv, points.csv and sweep.png, and "
        "record the best few points as bags.")
    add_common_args(p)
    p.add_argument("--grid", nargs="+", required=True, metavar="NAME=START:STOP:COUNT",
                   help="a firmware parameter and COUNT evenly spaced values, e.g. "
                   "posCtlPid.xKp=1.5:3.5:9 (with --random, COUNT may be omitted)")
    p.add_argument("--random", type=int, default=None, metavar="K",
                   help="K points drawn uniformly in the grid's box instead of the grid")
    p.add_argument("--sample-seed", type=int, default=0,
                   help="seed of the --random sampler (default 0)")
    p.add_argument("--seeds", default="0", help="noise seeds: '0', '0,1,2' or '0-3'")
    p.add_argument("--best", type=int, default=3, help="best points to record as bags")
    p.add_argument("--robust", choices=("max", "mean"), default="max",
                   help="cost over seeds: worst (default) or mean flight time (a sequence "
                   "plan's: tracking RMS)")
    p.set_defaults(func=cmd_sweep)
    return p


def cmd_sweep(args: argparse.Namespace) -> int:
    """Run the sweep; 0 if at least one point completed on every seed, else 1."""
    cfg, plan, overrides = load_setup(args)
    sequence = isinstance(plan, SequencePlan)
    what, unit = cost_name(plan)
    variant = cfg.firmware_variant
    specs = parse_grid(args.grid, variant, allow_no_count=args.random is not None)
    if args.max_flights < 1:
        raise ConfigError("--max-flights", f"must be >= 1, got {args.max_flights}")
    n_points = args.random if args.random is not None else math.prod(
        sp.count for sp in specs)
    check_flight_count(n_points * count_seeds(args.seeds), args.max_flights,
                       f"{n_points:,} points x {count_seeds(args.seeds):,} seeds")
    seeds = parse_seeds(args.seeds)
    if args.best < 0:
        raise ConfigError("--best", f"must be >= 0, got {args.best}")
    points = (random_points(specs, args.random, args.sample_seed, variant)
              if args.random is not None else grid_points(specs))
    out = run_dir(args, "sweep", "sweep.csv")
    params = [p for p in points for _ in seeds]
    flight_seeds = [s for _ in points for s in seeds]
    print(f"sweep: plan {plan.name}, profile {cfg.profile}, firmware {variant}: "
          f"{len(points)} points x {len(seeds)} seeds = {len(params)} flights, at most "
          f"{plan.timeout:g} s simulated each: "
          f"{estimate_text(len(params), plan.timeout, sequence)}; cost = {args.robust} "
          f"{what} ({unit})",
          file=sys.stderr)
    names = [s.name for s in specs]
    summaries: list[dict[str, Any]] = []
    bar = ProgressBar("sweep", dt=cfg.vehicle.dt)
    done_before = 0
    with catch_interrupts(exiting=True), (out / "sweep.csv").open("w", newline="") as fh:
        flights = _flights_writer(fh, names, len(getattr(plan, "waypoints", ())), sequence)
        try:
            for lo in range(0, len(params), BATCH_FLIGHTS):
                hi = min(lo + BATCH_FLIGHTS, len(params))

                def progress(done: int, total: int, tick: int,
                             _base: int = done_before) -> None:
                    bar(_base + done, len(params), tick)

                batch = run_batch(cfg, plan, params[lo:hi], flight_seeds[lo:hi],
                                  workers=args.workers, progress=progress)
                summaries += batch
                flights(batch)  # streamed: a stopped sweep keeps every flight flown
                fh.flush()
                done_before = hi
                check()  # a signal stops the sweep between two batches
        except Interrupted as exc:
            bar.close()
            print(f"sweep: {exc.signame} received: {len(summaries)} of {len(params)} "
                  f"flights flown, in {out / 'sweep.csv'}", file=sys.stderr)
            return exc.exit_code
    bar.close()
    k = len(seeds)
    scores = [score(summaries[i * k:(i + 1) * k], args.robust) for i in range(len(points))]
    _write_points(out / "points.csv", names, points, scores)
    plot_sweep(out / "sweep.png", specs, points, scores, grid=args.random is None,
               label=f"{what} ({unit})",
               title=f"plan {plan.name}, {cfg.profile}, firmware {variant}, "
               f"{args.robust} over {k} seed(s)")
    order = sorted(range(len(points)), key=lambda i: scores[i].cost)
    best = []
    for rank, i in enumerate(order[:args.best], start=1):
        point = points[i]
        result = record_flight(args, overrides, plan, point, seeds[0], out / f"best_{rank}")
        batch = summaries[i * k]
        same = all(result.to_dict()[key] == batch[key] for key in SUMMARY_KEYS)
        if not same:
            print(f"sweep: warning: best_{rank} re-flown with run_fast differs from the "
                  "batch summary", file=sys.stderr)
        best.append({"rank": rank, "params": point, "cost": scores[i].cost,
                     "flight_times": list(scores[i].flight_times),
                     "bag": str(out / f"best_{rank}" / "bag"), "batch_equal": same})
    write_json(out / "sweep.json", {"plan": plan.name, "profile": cfg.profile,
                                    "firmware_variant": variant, "grid": list(args.grid),
                                    "random": args.random, "seeds": seeds,
                                    "robust": args.robust, "best": best})
    _print_best(names, best, unit)
    print(f"sweep: wrote {out / 'sweep.csv'}, {out / 'points.csv'}, {out / 'sweep.png'}")
    return 0 if scores and min(sc.cost for sc in scores) < FAIL_COST else 1


def _print_best(names: Sequence[str], best: list[dict[str, Any]], unit: str) -> None:
    for b in best:
        gains = ", ".join(f"{n}={b['params'][n]:.4g}" for n in names)
        cost = "failed" if b["cost"] >= FAIL_COST else f"{b['cost']:.3f} {unit}"
        print(f"  best {b['rank']}: {gains}: {cost}  (bag {b['bag']})")


def _flights_writer(fh: Any, names: Sequence[str], n_wp: int, tracking: bool = False
                    ) -> Callable[[Sequence[dict[str, Any]]], None]:
    """Write sweep.csv's header to ``fh``; return the function that appends flights
    (``tracking``: a sequence plan's, with its tracking columns)."""
    w = csv.writer(fh)
    w.writerow([*names, "seed", "status", "flight_time_s", "max_overshoot_m",
                *(f"overshoot_wp{i + 1}_m" for i in range(n_wp)), "max_tilt_deg",
                "restarts", "ticks", "crash_reason",
                *(("tracking_rms_m", "tracking_max_m") if tracking else ())])

    def blank(x: Any) -> Any:
        return "" if x is None else x

    def write(summaries: Sequence[dict[str, Any]]) -> None:
        for s in summaries:
            w.writerow([*(s["params"][n] for n in names), s["seed"], s["status"],
                        blank(s["flight_time"]),
                        s["max_overshoot"], *s["overshoot"], s["max_tilt_deg"],
                        sum(wp["restarts"] for wp in s["waypoints"]), s["ticks"],
                        s["crash_reason"] or "",
                        *((blank(s["tracking_rms"]), blank(s["tracking_max"])) if tracking
                          else ())])
    return write


def _write_points(path: Path, names: Sequence[str], points: Sequence[dict[str, float]],
                  scores: Sequence[CandidateScore]) -> None:
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow([*names, "cost", "complete_seeds", "seeds", "mean_flight_time_s"])
        for p, sc in zip(points, scores, strict=True):
            times = [t for t in sc.flight_times if t is not None]
            w.writerow([*(p[n] for n in names), round(sc.cost, 6), sc.complete, sc.seeds,
                        round(sum(times) / len(times), 6) if times else ""])


def plot_sweep(path: Path, specs: Sequence[GridSpec], points: Sequence[dict[str, float]],
               scores: Sequence[CandidateScore], grid: bool, title: str,
               label: str = "flight time (s)") -> None:
    """Heat map (2-parameter grid) or scatter of the cost; failed points drawn as grey x."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.0, 5.2), dpi=110)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    cost = np.array([s.cost for s in scores])
    ok = cost < FAIL_COST
    names = [s.name for s in specs]
    best = int(np.argmin(cost)) if len(cost) else None
    if grid and len(specs) == 2:
        xs, ys = specs[0].values(), specs[1].values()
        z = np.where(ok, cost, np.nan).reshape(len(xs), len(ys)).T
        im = ax.imshow(z, origin="lower", aspect="auto", cmap="viridis",
                       extent=_extent(xs, ys))
        fig.colorbar(im, ax=ax, label=label)
        fx = [p[names[0]] for p, o in zip(points, ok, strict=True) if not o]
        fy = [p[names[1]] for p, o in zip(points, ok, strict=True) if not o]
        ax.scatter(fx, fy, marker="x", color="0.5", label="failed on a seed")
        ax.set_xlabel(names[0])
        ax.set_ylabel(names[1])
        if best is not None and ok[best]:
            ax.plot(points[best][names[0]], points[best][names[1]], "r*", ms=14,
                    label="best")
    elif len(specs) == 1:
        x = np.array([p[names[0]] for p in points])
        ax.plot(x[ok], cost[ok], "o-", label=label)
        if (~ok).any():
            top = cost[ok].max() if ok.any() else 1.0
            ax.plot(x[~ok], np.full((~ok).sum(), top), "x", color="0.5",
                    label="failed on a seed")
        ax.set_xlabel(names[0])
        ax.set_ylabel(label)
    else:
        x = np.array([p[names[0]] for p in points])
        y = np.array([p[names[1]] for p in points])
        sc = ax.scatter(x[ok], y[ok], c=cost[ok], cmap="viridis")
        if ok.any():
            fig.colorbar(sc, ax=ax, label=label)
        ax.scatter(x[~ok], y[~ok], marker="x", color="0.5", label="failed on a seed")
        if best is not None and ok[best]:
            ax.plot(x[best], y[best], "r*", ms=14, label="best")
        ax.set_xlabel(names[0])
        ax.set_ylabel(names[1])
        if len(names) > 2:
            title += f" (other axes: {', '.join(names[2:])})"
    ax.set_title(title, fontsize=9)
    handles, _ = ax.get_legend_handles_labels()
    if handles:
        ax.legend(fontsize=8, loc="best")
    fig.tight_layout()
    fig.savefig(path)


def _extent(xs: np.ndarray, ys: np.ndarray) -> tuple[float, float, float, float]:
    def half(v: np.ndarray) -> float:
        return float(v[1] - v[0]) / 2 if len(v) > 1 else 0.5

    return (float(xs[0]) - half(xs), float(xs[-1]) + half(xs),
            float(ys[0]) - half(ys), float(ys[-1]) + half(ys))
