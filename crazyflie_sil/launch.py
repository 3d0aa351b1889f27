"""Start the node graph for one flight and return its summary: :func:`run_graph`.

Two modes, the same node classes:

* ``multiprocess`` (default): five processes, ``python -m crazyflie_sil.nodes.<name>
  --ros-args -r __ns:=/<ns> --params-file <run params>``, like ``ros2 run`` would start them;
  the run's configuration travels in a params file the launcher writes (every value of the
  ``RunConfig``, the plan as a YAML file), so the nodes fly exactly what ``run_fast(cfg, plan)``
  flies. Each child prints one JSON line when it exits (its published counts, the plant's end
  status, the commander's result); stderr goes to ``<log_dir>/<node>.log``.
* ``inprocess``: the five nodes in this process on one executor (``events`` =
  ``rclpy.experimental.EventsExecutor``, or ``single``), driven by
  ``spin_until_future_complete`` loops because ``EventsExecutor.spin()`` never returns
  (design.md §8). Per-node arguments with ``use_global_arguments=False`` so that a namespace
  remap applies to these nodes only.

DDS: ``dds="local"`` (default) points every process at the shipped Fast DDS profile
(``crazyflie_sil.paths.dds_profile_path()``, loopback only, design.md §7) through
``FASTDDS_DEFAULT_PROFILES_FILE`` (in process: set in this process's environment, which
Fast DDS reads when the process creates its first participant); ``dds="system"`` leaves the
environment alone.
Isolation: without ``domain_id`` a run claims a ROS domain of its own for as long as it
flies (:func:`crazyflie_sil.domains.claim_domain`), so two runs on one machine never see
each other; ``domain_id`` joins the given one (the user's choice, e.g. to attach their own
nodes). SIGINT/SIGTERM to the launcher stop every node and the recorder closes the bag.
"""

import contextlib
import json
import math
import os
import secrets
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import yaml

from crazyflie_sil.config import RunConfig
from crazyflie_sil.domains import check_domain, claim_domain
from crazyflie_sil.errors import ConfigError
from crazyflie_sil.flight.plan import FlightPlan
from crazyflie_sil.flight.status import Status, run_status
from crazyflie_sil.paths import dds_profile_path
from crazyflie_sil.sim.fast import RunResult

NODES = ("plant", "recorder", "sensors", "controller", "commander")
"""Start order. The plant first: Fast DDS numbers the participants of a domain on a host in
start order, and with the shipped profile's unicast discovery a participant is found by
every other only if its number is below 4 — the plant must be findable by a second plant
(which is then refused) and by every tool."""
MODES = ("multiprocess", "inprocess")
EXECUTORS = ("events", "single")
_PACKAGE_PARENT = str(Path(__file__).resolve().parent.parent)


class GraphError(RuntimeError):
    """The graph could not run (a node failed to start); the message says which and why."""


def check_args(mode: str, executor: str, dds: str, real_time_factor: float,
               timeout_s: float, namespace: str) -> str:
    """The run arguments' one validation (``fly`` checks them in every mode, so that
    ``--fast`` refuses what the graph refuses); returns the namespace, stripped."""
    if mode not in MODES:
        raise ConfigError("mode", f"must be one of {', '.join(MODES)}, got {mode!r}")
    if executor not in EXECUTORS:
        raise ConfigError("executor", f"must be one of {', '.join(EXECUTORS)}, got {executor!r}")
    if dds not in ("local", "system"):
        raise ConfigError("dds", f"must be 'local' or 'system', got {dds!r}")
    if not (real_time_factor >= 0.0 and math.isfinite(real_time_factor)):
        raise ConfigError("real_time_factor", f"must be >= 0 (0 = as fast as possible), "
                          f"got {real_time_factor!r}")
    if not (timeout_s > 0.0 and math.isfinite(timeout_s)):
        raise ConfigError("timeout_s", f"must be > 0, got {timeout_s!r}")
    ns = namespace.strip("/")
    if not ns or not all(part.replace("_", "a").isalnum() and not part[0].isdigit()
                         for part in ns.split("/")):
        raise ConfigError("namespace", f"not a valid ROS namespace: {namespace!r}")
    return ns


def write_run_files(cfg: RunConfig, plan: FlightPlan, directory: Path,
                    extra: dict[str, Any]) -> Path:
    """Write ``plan.yaml`` and ``run_params.yaml`` (a ROS 2 params file for every node)."""
    from crazyflie_sil.nodes.params import run_params_yaml

    plan_file = directory / "plan.yaml"
    plan_file.write_text(yaml.safe_dump(plan.to_dict(), sort_keys=False))
    params = run_params_yaml(cfg, str(plan_file), extra)
    params_file = directory / "run_params.yaml"
    params_file.write_text(yaml.safe_dump(params, sort_keys=False))
    return params_file


def _summary(end: dict[str, Any] | None, result: dict[str, Any] | None, dt: float,
             out: Path | None, extra: dict[str, Any]) -> RunResult:
    end = end or {}
    k = int(end.get("tick", 0))
    status = run_status(result, end)
    reason = str((result or {}).get("reason") or end.get("reason") or extra.get("error", ""))
    return RunResult(status=status, flight_time=(result or {}).get("flight_time"),
                     waypoints=list((result or {}).get("waypoints") or []), ticks=k + 1,
                     sim_time=k * dt, wall_time=float(end.get("wall_time", 0.0)),
                     reason=reason, bag=out, extra=extra)


def run_graph(cfg: RunConfig, plan: FlightPlan, out: Path | None, mode: str = "multiprocess",
              real_time_factor: float = 0.0, executor: str = "events", namespace: str = "cf1",
              dds: str = "local", timeout_s: float = 10.0, *, domain_id: int | None = None,
              log_dir: Path | None = None, startup_timeout_s: float = 60.0,
              on_started: Callable[[dict[str, subprocess.Popen]], None] | None = None
              ) -> RunResult:
    """Fly ``plan`` with ``cfg`` on the ROS 2 node graph; record a bag to ``out`` (None: no
    recorder, the plant does not wait for one).

    Returns the commander's summary as a :class:`RunResult` (``wall_time`` is the flight loop
    from t_0 to the end; ``extra`` has ``wall_total``, ``published`` counts per node,
    ``bag_counts``, ``exit_codes``, ``log_dir``). A run that cannot finish ends as ``timeout``
    (no input for ``timeout_s`` wall seconds; the reason names the topic) or ``crashed``;
    ``interrupted`` after SIGINT/SIGTERM. Raises :class:`ConfigError` for a bad argument and
    :class:`GraphError` when a node process fails to start. ``on_started`` (multiprocess)
    is called with the node processes by name once they are started (tests, tools).
    ``domain_id``: None claims a free ROS domain for the run (``extra["domain_id"]`` says
    which), an id joins that domain.
    """
    ns = check_args(mode, executor, dds, real_time_factor, timeout_s, namespace)
    if domain_id is not None:
        try:
            domain_id = check_domain(domain_id, "domain_id")
        except ValueError as exc:
            raise ConfigError("domain_id", str(exc).split(": ", 1)[1]) from exc
    with contextlib.ExitStack() as stack:
        if domain_id is None:
            domain_id = stack.enter_context(claim_domain())
        result = _run_graph(cfg, plan, out, mode, real_time_factor, executor, ns, dds,
                            timeout_s, domain_id, log_dir, startup_timeout_s, on_started)
    result.extra["domain_id"] = domain_id
    return result


def _run_graph(cfg: RunConfig, plan: FlightPlan, out: Path | None, mode: str,
               real_time_factor: float, executor: str, ns: str, dds: str, timeout_s: float,
               domain_id: int, log_dir: Path | None, startup_timeout_s: float,
               on_started: Callable[[dict[str, subprocess.Popen]], None] | None
               ) -> RunResult:
    out = Path(out) if out is not None else None
    if out is not None and out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise ConfigError("out", f"{out} exists and is not an empty directory")
    work = Path(tempfile.mkdtemp(prefix="crazyflie_sil_run_"))
    # the bag directory travels in the params file (YAML-quoted there), not as ``-p out:=…``,
    # which ROS parses as YAML: a ``#`` or ``: `` in the path would change it or kill the node
    # every node of this run obeys only this run's plant (SimNode.check_run): a node of
    # another run that joined the same domain and namespace is refused, not obeyed
    run_id = f"{os.getpid()}-{secrets.token_hex(4)}"
    extra_params = {"record": out is not None, "with_commander": True, "run_id": run_id,
                    "out": str(out.resolve()) if out is not None else "",
                    "timeout_s": float(timeout_s), "real_time_factor": float(real_time_factor),
                    "startup_timeout_s": float(startup_timeout_s)}
    keep = False
    try:
        params_file = write_run_files(cfg, plan, work, extra_params)
        if mode == "inprocess":
            result = _run_inprocess(cfg, out, params_file, ns, executor, dds, domain_id,
                                    timeout_s)
        else:
            logs = Path(log_dir) if log_dir is not None else work / "logs"
            result = _run_multiprocess(cfg, out, params_file, ns, executor, dds, domain_id,
                                       timeout_s, startup_timeout_s, logs, on_started)
            keep = log_dir is None and result.status != Status.COMPLETE  # a failure's logs
        result.extra["run_id"] = run_id
        return result
    except GraphError:
        keep = log_dir is None
        raise
    finally:
        if not keep:
            shutil.rmtree(work, ignore_errors=True)


# -- in one process ---------------------------------------------------------------------
def _run_inprocess(cfg: RunConfig, out: Path | None, params_file: Path, ns: str,
                   executor: str, dds: str, domain_id: int | None,
                   timeout_s: float) -> RunResult:
    import rclpy
    from rclpy.context import Context
    from rclpy.signals import SignalHandlerOptions

    from crazyflie_sil.nodes.base import Signals, SimNode, make_executor, spin_until
    from crazyflie_sil.nodes.commander import CommanderNode
    from crazyflie_sil.nodes.controller import ControllerNode
    from crazyflie_sil.nodes.plant import PlantNode
    from crazyflie_sil.nodes.recorder import RecorderNode
    from crazyflie_sil.nodes.sensors import SensorsNode

    if dds == "local":
        # Read by Fast DDS when this process creates its first participant (design.md §7).
        os.environ["FASTDDS_DEFAULT_PROFILES_FILE"] = str(dds_profile_path())
    os.environ["RMW_IMPLEMENTATION"] = "rmw_fastrtps_cpp"
    context = Context()
    rclpy.init(context=context, domain_id=domain_id,
               signal_handler_options=SignalHandlerOptions.NO)
    args = ["--ros-args", "-r", f"__ns:=/{ns}", "--params-file", str(params_file)]
    common = {"context": context, "use_global_arguments": False}
    classes: list[tuple[type[SimNode], list[str]]] = []
    if out is not None:
        classes.append((RecorderNode, []))
    classes += [(SensorsNode, []), (ControllerNode, []), (CommanderNode, []), (PlantNode, [])]
    nodes: list[SimNode] = []
    ex = None
    wall0 = time.perf_counter()
    try:
        from crazyflie_sil.nodes.params import check_parameter_names

        for cls, more in classes:
            nodes.append(cls(cli_args=args + more, **common))
            check_parameter_names(nodes[-1])
        plant = nodes[-1]
        assert isinstance(plant, PlantNode)
        for n in nodes[:-1]:
            plant.sim_clock.drive(n)  # one process: the plant sets every clock, no /clock
        ex = make_executor(executor, context)
        for n in nodes:
            ex.add_node(n)
        with Signals() as sig:
            spin_until(ex, nodes, sig, after_end_s=timeout_s + 2.0)
            interrupted = sig.name
        for n in nodes:
            n.close()
        reports = {n.get_name(): n.report() for n in nodes}
    finally:
        for n in nodes:
            try:
                n.close()
            finally:
                if ex is not None:
                    ex.remove_node(n)
                n.destroy_node()
        if ex is not None:
            ex.shutdown(timeout_sec=1.0)
        if context.ok():
            rclpy.shutdown(context=context)
    extra = {"mode": "inprocess", "executor": executor,
             "wall_total": time.perf_counter() - wall0,
             "published": {k: v["published"] for k, v in reports.items()},
             "exit_codes": {k: v["exit_code"] for k, v in reports.items()}}
    if "recorder" in reports:
        extra["bag_counts"] = reports["recorder"]["counts"]
    if not reports["plant"].get("end"):
        extra["error"] = reports["plant"].get("error") or "the plant did not run"
    result = _summary(reports["plant"].get("end"), reports["commander"].get("result"),
                      cfg.vehicle.dt, out, extra)
    if interrupted:
        result.status, result.reason = Status.INTERRUPTED.value, f"{interrupted} received"
    return result


# -- one process per node ---------------------------------------------------------------
def child_env(dds: str, domain_id: int | None) -> dict[str, str]:
    """Environment of a node process: the loopback DDS profile unless ``dds="system"``."""
    env = dict(os.environ)
    if dds == "local":
        env["FASTDDS_DEFAULT_PROFILES_FILE"] = str(dds_profile_path())
    env["RMW_IMPLEMENTATION"] = "rmw_fastrtps_cpp"
    if domain_id is not None:
        env["ROS_DOMAIN_ID"] = str(domain_id)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (_PACKAGE_PARENT, env.get("PYTHONPATH"))
                                        if p)
    env.setdefault("PYTHONUNBUFFERED", "1")
    return env


def node_command(name: str, params_file: Path, ns: str, executor: str,
                 more: list[str] | None = None) -> list[str]:
    """``python -m crazyflie_sil.nodes.<name> --executor … --ros-args …`` for one node."""
    return [sys.executable, "-m", f"crazyflie_sil.nodes.{name}", "--executor", executor,
            "--ros-args", "-r", f"__ns:=/{ns}", "--params-file", str(params_file),
            *(more or [])]


def _read_report(path: Path) -> dict[str, Any] | None:
    from crazyflie_sil.nodes.base import RESULT_PREFIX

    try:
        lines = path.read_text(errors="replace").splitlines()
    except OSError:
        return None
    for line in reversed(lines):
        if line.startswith(RESULT_PREFIX):
            try:
                return json.loads(line[len(RESULT_PREFIX):])
            except ValueError:
                return None
    return None


def _tail(path: Path, n: int = 12) -> str:
    try:
        return "\n".join(path.read_text(errors="replace").splitlines()[-n:])
    except OSError:
        return ""


def _run_multiprocess(cfg: RunConfig, out: Path | None, params_file: Path, ns: str,
                      executor: str, dds: str, domain_id: int | None, timeout_s: float,
                      startup_timeout_s: float, logs: Path,
                      on_started: Callable[[dict[str, subprocess.Popen]], None] | None = None
                      ) -> RunResult:
    logs.mkdir(parents=True, exist_ok=True)
    env = child_env(dds, domain_id)
    names = [n for n in NODES if n != "recorder" or out is not None]
    procs: dict[str, subprocess.Popen] = {}
    files = []
    wall0 = time.perf_counter()
    try:
        with _signals() as sig:
            for name in names:
                more: list[str] = []
                stdout = open(logs / f"{name}.out", "w")  # noqa: SIM115 - closed in finally
                stderr = open(logs / f"{name}.log", "w")  # noqa: SIM115
                files += [stdout, stderr]
                procs[name] = subprocess.Popen(node_command(name, params_file, ns, executor,
                                                            more),
                                               stdout=stdout, stderr=stderr, env=env,
                                               stdin=subprocess.DEVNULL)
                if name == "plant":
                    _wait_ready(procs["plant"], logs / "plant.log", startup_timeout_s, sig)
            if on_started is not None:
                on_started(procs)
            died = _wait(procs, sig, timeout_s)
            interrupted = sig.name
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.kill()
                p.wait()
        for f in files:
            f.close()
    reports = {name: _read_report(logs / f"{name}.out") for name in names}
    codes = {name: p.returncode for name, p in procs.items()}
    bad = [n for n in names if codes[n] == 2]
    if bad:
        raise GraphError(f"node {bad[0]} refused its parameters (exit 2):\n"
                         f"{_tail(logs / f'{bad[0]}.log')}")
    extra = {"mode": "multiprocess", "executor": executor, "log_dir": str(logs),
             "wall_total": time.perf_counter() - wall0,
             "published": {n: (r or {}).get("published", {}) for n, r in reports.items()},
             "exit_codes": codes}
    if reports.get("recorder"):
        extra["bag_counts"] = reports["recorder"].get("counts", {})
    plant = reports.get("plant") or {}
    if not plant.get("end"):
        extra["error"] = plant.get("error") or (
            f"the plant process ended without an end status (exit {codes.get('plant')}):\n"
            f"{_tail(logs / 'plant.log')}")
    commander = reports.get("commander") or {}
    result = _summary(plant.get("end"), commander.get("result"), cfg.vehicle.dt, out, extra)
    if died is not None:  # the cause, not what the others then missed
        name, code = died
        result.status = Status.ABORTED.value
        result.reason = (f"node {name} {_exit_text(code)} during the flight; its log "
                         f"({logs / f'{name}.log'}) ends:\n{_tail(logs / f'{name}.log', 6)}")
        extra["error"] = result.reason
    elif interrupted:
        result.status, result.reason = Status.INTERRUPTED.value, f"{interrupted} received"
    return result


def _exit_text(code: int | None) -> str:
    """``exited with status 1`` / ``was killed by signal 9 (SIGKILL)``."""
    if code is not None and code < 0:
        try:
            name = signal.Signals(-code).name
        except ValueError:
            name = "?"
        return f"was killed by signal {-code} ({name})"
    return f"exited with status {code}"


def _signals() -> Any:
    from crazyflie_sil.nodes.base import Signals

    return Signals()


def _wait_ready(plant: subprocess.Popen, log: Path, timeout_s: float, sig: Any) -> None:
    """Until the plant's participant exists (its "plant ready" log line), so that it is the
    domain's first participant on this host. Why: with the shipped profile's unicast
    discovery a participant is found by all others only if its number is below 4
    (participants are numbered in creation order); a second plant must find this one."""
    from crazyflie_sil.nodes.plant import READY_LINE

    deadline = time.monotonic() + timeout_s
    while plant.poll() is None and not sig.caught and time.monotonic() < deadline:
        try:
            if READY_LINE in log.read_text(errors="replace"):
                return
        except OSError:
            pass
        time.sleep(0.01)


def _wait(procs: dict[str, subprocess.Popen], sig: Any, timeout_s: float
          ) -> tuple[str, int] | None:
    """Until every node has exited: the plant ends the run, the others follow it. A node
    that dies while the plant still flies (non-zero exit, a signal) stops the run at once —
    the others are sent SIGTERM, so the recorder closes the bag — and is returned
    ``(name, returncode)``, to be named as the cause (and not the topic it stopped)."""
    forwarded = False
    plant_done: float | None = None
    grace = 2 * timeout_s + 5.0
    died: tuple[str, int] | None = None
    while any(p.poll() is None for p in procs.values()):
        now = time.monotonic()
        if died is None and plant_done is None and not sig.caught:
            for name, p in procs.items():
                code = p.poll()
                if code not in (None, 0) and (name == "plant" or procs["plant"].poll() is None):
                    died = (name, code)
                    print(f"crazyflie-sil: node {name} {_exit_text(code)}; stopping the run",
                          file=sys.stderr, flush=True)
                    for q in procs.values():
                        if q.poll() is None:
                            q.send_signal(signal.SIGTERM)
                    forwarded = True
                    plant_done = now
                    break
        if sig.caught and not forwarded:
            forwarded = True
            for p in procs.values():
                if p.poll() is None:
                    p.send_signal(signal.SIGTERM)
            plant_done = now  # give them the grace period to close, then kill
        plant = procs["plant"]
        if plant.poll() is not None and plant_done is None:
            plant_done = now
        if plant_done is not None and now - plant_done > (5.0 if forwarded else grace):
            for p in procs.values():
                if p.poll() is None:
                    p.terminate()
            deadline = time.monotonic() + 3.0
            while time.monotonic() < deadline and any(p.poll() is None for p in procs.values()):
                time.sleep(0.02)
            return died
        time.sleep(0.02)
    return died
