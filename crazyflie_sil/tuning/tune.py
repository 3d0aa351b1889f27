"""``crazyflie-sil tune``: minimise a plan's flight time over firmware gains (Lab 3 in sim).

Method (derivative-free, bounded, batch-friendly):

1. **Baseline**: the plan's Table 5 gains, one batch over the K noise seeds.
2. **Differential evolution** (``scipy.optimize.differential_evolution``, ``vectorized``):
   every generation is *one* batch — all candidates × all seeds fly together — which is
   what makes the batch fast path pay off. The initial population holds the Table 5 gains
   (so the result is never worse than them), perturbations around them and a Latin
   hypercube over the bounds (:func:`initial_population`).
3. Optional **Nelder–Mead** polish (``--polish N`` evaluations, bounded), each evaluation
   one batch over the K seeds.
4. The best gains are rounded to 3 decimals (what one types into cflib), re-flown over the
   seeds with the full plan, and the winner is recorded as a bag with ``run_fast``.

Cost of a candidate: its worst (or mean, ``--robust mean``) flight time over the seeds;
a crash or a missed waypoint on any seed costs :data:`~.objective.FAIL_COST` and up. A
sequence plan's cost is its tracking RMS instead (its flight time is its steps'), and its
search flights are not cut off.
During the search flights are cut off at ``--cutoff`` seconds (default: twice the
baseline's worst flight time): a flight still going then cannot beat the baseline, and
cutting it keeps one slow candidate from holding up a whole generation. Flights that finish
before the cut-off are identical to uncut ones (the timeout only acts at its own tick).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from crazyflie_sil.batch import flight_params, run_batch
from crazyflie_sil.config import RunConfig
from crazyflie_sil.errors import ConfigError
from crazyflie_sil.flight.plan import FlightPlan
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
from .spec import check_flight_count, parse_bounds, parse_params

__all__ = ["DEFAULT_PARAMS", "Tuner", "add_tune_parser", "cflib_lines", "cmd_tune",
           "default_bounds", "initial_population"]

DEFAULT_PARAMS = tuple(f"posCtlPid.{ax}{g}" for ax in "xyz" for g in ("Kp", "Ki", "Kd"))
"""The gains Lab 3 tuned: the position PID of each axis (report §IV, Table 5)."""


def default_bounds(name: str, start: float) -> tuple[float, float]:
    """A sensible search box: stable position-PID ranges around Table 5, else a factor
    of 4 down and 3 up from the start value; always widened to contain the start."""
    leaf = name.rsplit(".", 1)[-1]
    if name.startswith("posCtlPid.") and leaf.endswith("Kp"):
        lo, hi = 0.5, 6.0
    elif name.startswith("posCtlPid.") and leaf.endswith("Ki"):
        lo, hi = 0.0, 2.0
    elif name.startswith("posCtlPid.") and leaf.endswith("Kd"):
        lo, hi = -0.3, 0.6
    elif leaf.lower().endswith("kff"):
        lo, hi = 0.0, 1.0
    elif start > 0:
        lo, hi = start / 4.0, start * 3.0
    elif start < 0:
        lo, hi = start * 3.0, start / 4.0
    else:
        lo, hi = 0.0, 1.0
    return min(lo, start), max(hi, start)


def cflib_lines(params: dict[str, float]) -> list[str]:
    """The gains as cflib calls (values as strings, as ``cf.param.set_value`` takes them)."""
    return [f"cf.param.set_value('{k}', '{_fmt(v)}')" for k, v in params.items()]


def _fmt(v: float) -> str:
    text = f"{v:.6f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def initial_population(x0: Sequence[float], bounds: Sequence[tuple[float, float]],
                       size: int, seed: int) -> np.ndarray:
    """The first generation: the start gains, half the rest scattered around them (±15 %
    of each range, Gaussian) and half a Latin hypercube over the whole box.

    Why not only the hypercube: most of a 9-D gain box flies plan A badly (restarts,
    time-outs), so a uniform start spends generations just finding the region the lab's
    gains are already in; the local half exploits them, the hypercube half keeps the search
    global.
    """
    from scipy.stats import qmc

    lo = np.array([b[0] for b in bounds])
    hi = np.array([b[1] for b in bounds])
    rng = np.random.Generator(np.random.PCG64(seed))
    n_local = (size - 1) // 2
    local = np.asarray(x0) + rng.normal(0.0, 0.15, (n_local, len(lo))) * (hi - lo)
    lhs = qmc.LatinHypercube(d=len(lo), rng=rng).random(size - 1 - n_local)
    pop = np.vstack([np.asarray(x0)[None, :], local, lo + lhs * (hi - lo)])
    return np.clip(pop, lo, hi)


class Tuner:
    """Evaluates candidates (dicts of the tuned parameters) over the K seeds, in batches,
    with a cache (DE re-proposes survivors; a flight is never flown twice)."""

    def __init__(self, cfg: RunConfig, plan: FlightPlan | SequencePlan, names: Sequence[str],
                 seeds: Sequence[int], robust: str = "max", workers: int | None = None,
                 verbose: bool = True) -> None:
        self.cfg = cfg
        self.plan = plan
        self.search_plan: FlightPlan | SequencePlan | None = None  # set once the cut-off is known
        self.names = list(names)
        self.seeds = list(seeds)
        self.robust = robust
        self.workers = workers
        self.verbose = verbose
        self.cache: dict[tuple[float, ...], CandidateScore] = {}
        self.flights = 0
        self.batches = 0
        self.history: list[dict[str, Any]] = []
        self.best: tuple[float, dict[str, float]] | None = None
        self.full_plan_summaries: dict[tuple[float, ...], list[dict[str, Any]]] = {}
        self.unit = cost_name(plan)[1]

    def candidate(self, x: Sequence[float]) -> dict[str, float]:
        return {n: float(v) for n, v in zip(self.names, x, strict=True)}

    def evaluate(self, xs: Sequence[Sequence[float]], plan: FlightPlan | None = None,
                 label: str = "") -> list[CandidateScore]:
        """Scores of ``xs``: one batch of (new candidates × seeds). Without ``plan`` the
        search plan (with its cut-off) is flown and results are cached; with the full plan
        (baseline, verification) the summaries are kept in ``full_plan_summaries``."""
        use_cache = plan is None
        plan = plan or self.search_plan
        assert plan is not None
        keys = [tuple(float(v) for v in x) for x in xs]
        todo = [k for k in dict.fromkeys(keys) if not (use_cache and k in self.cache)]
        if todo:
            params = [self.candidate(k) for k in todo for _ in self.seeds]
            seeds = [s for _ in todo for s in self.seeds]
            bar = ProgressBar(f"tune {label}".strip(), dt=self.cfg.vehicle.dt)
            t0 = time.perf_counter()
            summaries = run_batch(self.cfg, plan, params, seeds, workers=self.workers,
                                  progress=bar if bar.tty else None)
            bar.close()
            self.flights += len(params)
            self.batches += 1
            check()  # a signal stops the tuning between two batches
            k = len(self.seeds)
            new = {key: score(summaries[i * k:(i + 1) * k], self.robust)
                   for i, key in enumerate(todo)}
            if not use_cache:
                for i, key in enumerate(todo):
                    self.full_plan_summaries[key] = summaries[i * k:(i + 1) * k]
                if self.verbose:
                    print(f"tune: batch {self.batches} ({label}): {len(todo)} candidates x "
                          f"{k} seeds in {time.perf_counter() - t0:.1f} s", file=sys.stderr)
                return [new[key] for key in keys]
            self.cache.update(new)
            for key, sc in new.items():
                if self.best is None or sc.cost < self.best[0]:
                    self.best = (sc.cost, self.candidate(key))
            best = min(new.values(), key=lambda s: s.cost)
            self.history.append({"batch": self.batches, "label": label,
                                 "candidates": len(todo), "flights": len(params),
                                 "wall_s": round(time.perf_counter() - t0, 3),
                                 "batch_best_cost": best.cost,
                                 "best_cost": self.best[0] if self.best else None})
            if self.verbose:
                print(f"tune: batch {self.batches} ({label}): {len(todo)} candidates x "
                      f"{k} seeds in {time.perf_counter() - t0:.1f} s; best so far "
                      f"{_cost_text(self.best[0], self.unit)}", file=sys.stderr)
        return [self.cache[key] for key in keys]


def _cost_text(cost: float, unit: str = "s") -> str:
    return "failed" if cost >= FAIL_COST else f"{cost:.3f} {unit}"


def add_tune_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register ``tune`` on a ``parser.add_subparsers()`` object (handler → exit code)."""
    p = subparsers.add_parser(
        "tune", help="minimise a plan's flight time over firmware gains",
        description="Differential evolution (one batch of flights per generation) from the "
        "plan's Table 5 gains, robust over K noise seeds; prints the best gains as cflib "
        "calls and records the winning flight as a bag.")
    add_common_args(p)
    p.add_argument("--params", default=",".join(DEFAULT_PARAMS),
                   help="comma-separated firmware parameters to tune "
                   "(default: the position PID gains posCtlPid.{x,y,z}{Kp,Ki,Kd})")
    p.add_argument("--bounds", nargs="+", default=None, metavar="NAME=LO:HI",
                   help="search bounds (default: see crazyflie_sil.tuning.tune.default_bounds)")
    p.add_argument("--seeds", type=int, default=3, metavar="K",
                   help="noise seeds 0..K-1 every candidate flies (default 3)")
    p.add_argument("--robust", choices=("max", "mean"), default="max",
                   help="cost over seeds: worst (default) or mean flight time")
    p.add_argument("--population", type=int, default=None,
                   help="candidates per generation (default 6 per parameter, at least 12)")
    p.add_argument("--generations", type=int, default=8,
                   help="differential-evolution generations after the initial one")
    p.add_argument("--polish", type=int, default=0, metavar="N",
                   help="Nelder-Mead evaluations after the evolution (default 0)")
    p.add_argument("--cutoff", type=float, default=None, metavar="S",
                   help="cut search flights off after S s (default 2x the baseline; a "
                   "sequence plan's: its timeout)")
    p.add_argument("--rng-seed", type=int, default=0, help="optimiser seed (default 0)")
    p.set_defaults(func=cmd_tune)
    return p


def cmd_tune(args: argparse.Namespace) -> int:
    """Tune; 0 if the final gains complete the plan on every seed, else 1."""
    cfg, plan, overrides = load_setup(args)
    variant = cfg.firmware_variant
    names = parse_params(args.params, variant)
    if args.seeds < 1:
        raise ConfigError("--seeds", f"must be >= 1, got {args.seeds}")
    for opt in ("generations", "polish"):
        if getattr(args, opt) < 0:
            raise ConfigError(f"--{opt}", f"must be >= 0, got {getattr(args, opt)}")
    if args.population is not None and args.population < 5:
        raise ConfigError("--population", f"must be >= 5 (differential evolution's "
                          f"smallest), got {args.population}")
    if args.cutoff is not None and not args.cutoff > 0:
        raise ConfigError("--cutoff", f"must be > 0, got {args.cutoff}")
    bounds_given = parse_bounds(args.bounds, variant)
    unknown = sorted(set(bounds_given) - set(names))
    if unknown:
        raise ConfigError(f"--bounds {unknown[0]}", "is not one of the --params")
    start_tree = flight_params(cfg, plan, {})
    x0 = [start_tree[n] for n in names]
    bounds = []
    for n, v in zip(names, x0, strict=True):
        lo, hi = bounds_given.get(n, default_bounds(n, v))
        bounds.append((min(lo, v), max(hi, v)))
    d = len(names)
    population = args.population or max(12, 6 * d)
    size = max(1, math.ceil(population / d)) * d  # the initial population, then per generation
    if args.max_flights < 1:
        raise ConfigError("--max-flights", f"must be >= 1, got {args.max_flights}")
    n_max = args.seeds * (2 + size * (args.generations + 1) + args.polish)
    check_flight_count(n_max, args.max_flights, f"up to {args.seeds:,} seeds x (baseline + "
                       f"{size} candidates x {args.generations + 1} batches + "
                       f"{args.polish} polish steps + the check)")
    seeds = list(range(args.seeds))
    out = run_dir(args, "tune", "tune.json")
    print(f"tune: plan {plan.name}, profile {cfg.profile}, firmware {variant}; "
          f"{len(names)} parameters, {len(seeds)} seeds, cost = {args.robust} "
          f"{cost_name(plan)[0]}; at most {n_max:,} flights: "
          f"{estimate_text(n_max, plan.timeout, isinstance(plan, SequencePlan))}",
          file=sys.stderr)
    tuner = Tuner(cfg, plan, names, seeds, args.robust, args.workers)
    with catch_interrupts(exiting=True):
        try:
            return _tune(args, cfg, plan, overrides, names, x0, bounds, seeds, out, tuner,
                         variant, size)
        except Interrupted as exc:
            best = tuner.best
            text = ("none yet" if best is None else
                    f"cost {_cost_text(best[0], tuner.unit)} with " + ", ".join(
                        f"{n}={v:.4g}" for n, v in best[1].items()))
            print(f"tune: {exc.signame} received after {tuner.flights} flights; best so far: "
                  f"{text}", file=sys.stderr)
            return exc.exit_code


def _tune(args: argparse.Namespace, cfg: Any, plan: Any, overrides: dict[str, Any],
          names: list[str], x0: list[float], bounds: list[tuple[float, float]],
          seeds: list[int], out: Any, tuner: Tuner, variant: str, size: int) -> int:
    """Steps 1-4 of the module docstring (a signal stops them between two batches)."""

    # 1. baseline on the full plan
    before = tuner.evaluate([x0], plan=plan, label="baseline")[0]
    cutoff = args.cutoff
    if cutoff is None and isinstance(plan, SequencePlan):
        cutoff = plan.timeout  # its flights last as long as its steps: nothing to cut
    elif cutoff is None:
        cutoff = min(plan.timeout, 2.0 * before.cost) if before.ok else plan.timeout
    cutoff = min(cutoff, plan.timeout)
    tuner.search_plan = dataclasses.replace(plan, timeout=cutoff)
    if before.ok and max(before.flight_times) < cutoff:  # valid under the cut-off as well
        tuner.cache[tuple(x0)] = before
        tuner.best = (before.cost, tuner.candidate(x0))
    print(f"tune: before (plan gains): {_times_text(before, tuner.unit)}; search flights "
          f"cut off at "
          f"{cutoff:g} s", file=sys.stderr)

    # 2. differential evolution, one batch per generation
    from scipy.optimize import differential_evolution, minimize

    generation = [0]

    def batch_cost(xt: np.ndarray) -> np.ndarray:
        xs = np.atleast_2d(xt.T) if xt.ndim == 2 else np.atleast_2d(xt)
        label = "initial population" if generation[0] == 0 else f"generation {generation[0]}"
        generation[0] += 1
        return np.array([s.cost for s in tuner.evaluate(list(xs), label=label)])

    # the initial population is one batch, then one batch per generation
    differential_evolution(
        batch_cost, bounds, init=initial_population(x0, bounds, size, args.rng_seed),
        maxiter=args.generations, polish=False, vectorized=True, updating="deferred",
        rng=args.rng_seed)
    # 3. optional Nelder–Mead polish, one K-seed batch per evaluation
    if args.polish and tuner.best is not None:
        start = [tuner.best[1][n] for n in names]
        minimize(lambda x: tuner.evaluate([x], label="polish")[0].cost, start,
                 method="Nelder-Mead", bounds=bounds,
                 options={"maxfev": args.polish, "xatol": 1e-3, "fatol": 1e-3})

    # 4. round, verify on the full plan, record
    final, after = _finalise(tuner, plan, names, x0, before, bounds)
    improved = after.ok and (not before.ok or after.cost < before.cost)
    rec = record_flight(args, overrides, plan, final, seeds[0], out / "best")
    check = tuner.full_plan_summaries[tuple(final[n] for n in names)][0]
    same = all(rec.to_dict()[k] == check[k] for k in SUMMARY_KEYS)
    if not same:
        print("tune: warning: the recorded flight differs from the batch's summary",
              file=sys.stderr)
    lines = cflib_lines(final)
    result = {
        "plan": plan.name, "profile": cfg.profile, "firmware_variant": variant,
        "params": names, "bounds": {n: list(b) for n, b in zip(names, bounds, strict=True)},
        "seeds": seeds, "robust": args.robust, "cutoff_s": cutoff,
        "start": dict(zip(names, x0, strict=True)), "best": final,
        "before": _score_dict(before), "after": _score_dict(after), "improved": improved,
        "flights_flown": tuner.flights, "batches": tuner.batches, "history": tuner.history,
        "cflib": lines, "bag": str(out / "best" / "bag"), "bag_summary_equals_batch": same,
    }
    write_json(out / "tune.json", result)
    (out / "cflib.txt").write_text("\n".join(lines) + "\n")
    print(f"plan {plan.name}: before {_times_text(before, tuner.unit)}")
    print(f"plan {plan.name}: after  {_times_text(after, tuner.unit)}"
          + ("" if improved else "  (no improvement found: keeping the plan's gains)"))
    print("best gains (cflib):")
    for line in lines:
        print(f"  {line}")
    print(f"winning flight (seed {seeds[0]}): {rec.status}, flight time {rec.flight_time} s, "
          f"bag {out / 'best' / 'bag'}")
    print(f"{tuner.flights} flights in {tuner.batches} batches; results in {out / 'tune.json'}")
    return 0 if after.ok else 1


def _finalise(tuner: Tuner, plan: FlightPlan, names: Sequence[str], x0: Sequence[float],
              before: CandidateScore, bounds: Sequence[tuple[float, float]]
              ) -> tuple[dict[str, float], CandidateScore]:
    """Round the best candidate (3, then 4, then 6 decimals), keep the first rounding that
    still completes every seed on the full plan without being worse than the search said;
    fall back to the plan's own gains if nothing beats them."""
    start = tuner.candidate(x0)
    if tuner.best is None or tuner.best[0] >= FAIL_COST:
        return start, before
    best_cost, best = tuner.best
    if best == start:
        return start, before
    for decimals in (3, 4, 6):
        cand = {n: min(max(round(best[n], decimals), lo), hi)
                for n, (lo, hi) in zip(names, bounds, strict=True)}
        sc = tuner.evaluate([[cand[n] for n in names]], plan=plan, label="verify")[0]
        if sc.ok and sc.cost <= max(best_cost, before.cost if before.ok else math.inf):
            if before.ok and sc.cost >= before.cost:
                break
            return cand, sc
    return start, before


def _times_text(sc: CandidateScore, unit: str = "s") -> str:
    times = ", ".join("failed" if t is None else f"{t:.3f}" for t in sc.flight_times)
    return (f"flight times [{times}] s over {sc.seeds} seed(s), cost "
            f"{_cost_text(sc.cost, unit)}")


def _score_dict(sc: CandidateScore) -> dict[str, Any]:
    return {"cost": sc.cost, "complete": sc.complete, "seeds": sc.seeds,
            "flight_times": list(sc.flight_times)}
