"""What every node of the graph shares: publishing with a start gate, wall-clock house-keeping,
the end of the run, and the ``main()`` that runs one node in its own process.

Why a start gate: DDS discovery is asynchronous, and a reliable volatile topic delivers a
message only if *both* ends had matched each other before it was published — the writer
sends only to readers it knows, and a reader drops what was published before it knew the
writer. A message lost that way would stall the lockstep or break "counts in the bag =
counts published". So each node declares how many readers each of its publishers needs (its
consumers in design.md §4, plus the recorder when ``record`` is true) and how many writers
each of its inputs needs, checks both ends of its own topics, and then announces itself on
the latched ``graph/ready``; the plant publishes t_0 only when every node of the run has
announced itself, and re-sends t_0 slowly until the first command comes back (§5.1). After
the start nothing is checked per message.

Why wall-clock timers only: the loops are driven by stamped messages (§5.7); timers run on
the steady clock for house-keeping (re-sending t_0, the input timeout, flushing the bag) and
take no ``TimerInfo`` argument (design.md §8 pitfall).

Simulated time: every node runs with ``use_sim_time`` true (a user can still pass
``-p use_sim_time:=false``), so ``get_clock().now()`` — and any timer a user adds on the
node clock — follows ``/clock``. In its own process a node's clock follows ``/clock`` through
rclpy's ``TimeSource`` as usual. The plant owns time: it sets its own clock, and that of every
node sharing its process (:class:`SimClock`), directly with each tick instead of subscribing
to its own ``/clock`` — in one process that saves five deliveries per tick.
"""

import argparse
import json
import signal
import sys
import threading
import time
from collections.abc import Callable, Sequence
from typing import Any

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.context import Context
from rclpy.executors import Executor, SingleThreadedExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.publisher import Publisher
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Future
from rclpy.time import Time
from rclpy.utilities import remove_ros_args
from std_msgs.msg import String

from crazyflie_sil.errors import ConfigError
from crazyflie_sil.nodes import wire
from crazyflie_sil.streams import Stream

DEFAULT_NAMESPACE = "cf1"
USE_SIM_TIME = "use_sim_time"
HOUSEKEEPING_PERIOD_S = 0.02
EXIT_REFUSED = 3
"""Exit code of a node that refuses to run: a second plant in a namespace, or a node whose
``run_id`` is not the plant's."""
RESULT_PREFIX = "CRAZYFLIE_SIL_NODE "
"""Prefix of the one JSON line a node process prints on stdout when it exits (the launcher
reads it: published counts, the plant's end status, the commander's result)."""


class PublishBlocked(RuntimeError):
    """A keep-all publisher stayed blocked: one of its readers takes no more messages."""

    def __init__(self, topic: str, seconds: float) -> None:
        self.topic = topic
        super().__init__(f"publishing {topic} blocked for {seconds:g} s (wall clock): a reader "
                         "of it takes no messages (was the recorder killed?)")


class RawPublisher:
    """A publisher of raw CDR bytes with its own count, for the per-tick hot path.

    It calls the rclpy publisher's bound ``publish_raw`` directly (what ``Publisher.publish``
    does for ``bytes`` after a type check and a context manager: ~1 µs saved per message,
    a dozen messages per tick). A keep-all writer whose reader lags blocks for up to 100 ms
    and then fails: that is back-pressure from the recorder, so a failed publish is retried.
    """

    __slots__ = ("pub", "topic", "count", "_raw", "block_timeout_s")

    def __init__(self, pub: Publisher, block_timeout_s: float = 10.0) -> None:
        self.pub = pub
        self.topic = pub.topic_name
        self.count = 0
        self.block_timeout_s = block_timeout_s
        raw = getattr(pub, "_Publisher__publisher", None)
        self._raw = raw.publish_raw if raw is not None else pub.publish

    def send(self, data: bytes) -> None:
        try:
            self._raw(data)
        except _rclpy.RCLError:
            deadline = time.monotonic() + self.block_timeout_s
            while True:
                try:
                    self.pub.publish(data)
                    break
                except _rclpy.RCLError as exc:
                    if time.monotonic() > deadline:
                        raise PublishBlocked(self.topic, self.block_timeout_s) from exc
        self.count += 1

    def send_text(self, text: str) -> None:
        """std_msgs/String (rare: status topics), through the typed path."""
        self.pub.publish(String(data=text))
        self.count += 1


class SimClock:
    """The simulated time of the nodes in the plant's process, set by the plant each tick.

    A node handed to :meth:`drive` stops listening to ``/clock`` (its ``TimeSource`` is
    detached from it, which removes the subscription) and gets its ROS time from
    :meth:`set` instead — the same value ``/clock`` carries, without a message. A node whose
    ``use_sim_time`` is false is left alone.
    """

    def __init__(self) -> None:
        self._clocks: list[Any] = []

    def drive(self, node: Node) -> bool:
        if not node.get_parameter(USE_SIM_TIME).value:
            return False
        source = getattr(node, "_time_source", None)  # rclpy has no public accessor
        if source is None:
            return False
        source.detach_node()
        clock = node.get_clock()
        if clock not in self._clocks:
            self._clocks.append(clock)
        return True

    def set(self, t_ns: int) -> None:
        now = Time(nanoseconds=t_ns, clock_type=ClockType.ROS_TIME)
        for clock in self._clocks:
            clock.set_ros_time_override(now)


WAIT_NOTICE_S = 5.0
"""Wall seconds a node waits for its peers before it first says what it waits for."""


class SimNode(Node):
    """Base of the five nodes: a thin adapter around one core object."""

    NODE_NAME = "sim_node"

    def __init__(self, node_name: str | None = None, **node_kwargs: Any) -> None:
        node_kwargs.setdefault("namespace", DEFAULT_NAMESPACE)
        super().__init__(node_name or self.NODE_NAME, **node_kwargs)
        overrides = getattr(self, "_parameter_overrides", {})  # what params file and -p gave
        if USE_SIM_TIME not in overrides:
            self.set_parameters([Parameter(USE_SIM_TIME, Parameter.Type.BOOL, True)])
        self._finished = False
        self.on_finished: Callable[[], None] | None = None
        self.exit_code = 0
        self.error = ""
        self._outputs: list[RawPublisher] = []
        self._required: list[tuple[Publisher, int, str]] = []
        self._inputs: list[tuple[Any, int, str]] = []
        self._gate_open = False
        self._ready_pub: Publisher | None = None
        self._ready_timer: Any = None
        ns = self.get_namespace().strip("/")
        self.base_frame = f"{ns}/base_link" if ns else "base_link"
        self.enc = wire.encoders(self.base_frame)
        self.run_end: dict[str, Any] | None = None
        self._created = time.monotonic()
        self._last_input = self._created  # the inputs' watchdog (note_input, input_overdue)
        self._started = False
        self._timer_clock = Clock(clock_type=ClockType.STEADY_TIME)
        self._next_notice = WAIT_NOTICE_S
        self.run_id = ""  # set by declare_common: this node obeys only the plant of that run
        self._run_seen = False
        self._notice_timer = self.create_timer(1.0, self._waiting_notice,
                                               clock=self._timer_clock)

    def _waiting_notice(self) -> None:
        """A node started alone would wait for its peers silently for ever: say once in a
        while (after 5 s, 10 s, 20 s, …) what it waits for, and where."""
        if self._started or self.run_end is not None or self._finished:
            self._notice_timer.cancel()
            return
        waited = time.monotonic() - self._created
        if waited < self._next_notice:
            return
        self._next_notice *= 2
        missing = sorted({t for s, n, t in self._inputs if s.get_publisher_count() < n}
                         | {t for p, n, t in self._required if p.get_subscription_count() < n})
        what = (f"no peer yet on {', '.join(missing)}" if missing
                else "the plant has not started the run")
        self.get_logger().warning(
            f"waiting {waited:.0f} s for the run: {what} (ROS domain "
            f"{self.context.get_domain_id()}, namespace {self.get_namespace()}); start the "
            "other nodes with the same ROS_DOMAIN_ID and namespace, or Ctrl-C")

    @property
    def finished(self) -> bool:
        """True once this node is done with the run (the spin loop then stops)."""
        return self._finished

    @finished.setter
    def finished(self, value: bool) -> None:
        self._finished = value
        if value and self.on_finished is not None:
            self.on_finished()

    # -- publishing ---------------------------------------------------------------------
    def stream_publisher(self, msg_type: Any, topic: str, consumers: int,
                         record: bool) -> "RawPublisher":
        """A reliable keep-all publisher that needs ``consumers`` (+1 recorder) readers."""
        pub = RawPublisher(self.create_publisher(msg_type, topic, wire.STREAM_QOS),
                           getattr(self, "timeout_s", 10.0))
        self._outputs.append(pub)
        need = consumers + (1 if record else 0)
        if need:
            self._required.append((pub.pub, need, pub.topic))
        return pub

    def latched_publisher(self, topic: str) -> "RawPublisher":
        pub = RawPublisher(self.create_publisher(String, topic, wire.LATCHED_QOS))
        self._outputs.append(pub)
        return pub

    @property
    def published(self) -> dict[str, int]:
        """Messages published per topic (fully qualified names)."""
        return {p.topic: p.count for p in self._outputs}

    def stream_subscription(self, msg_type: Any, topic: str, callback: Callable[[bytes], None],
                            writers: int = 1) -> Any:
        """A raw, reliable keep-all subscription that needs ``writers`` matched publishers
        before this node reports ready (0: optional input)."""
        sub = self.create_subscription(msg_type, topic, callback, wire.STREAM_QOS, raw=True)
        if writers:
            self._inputs.append((sub, writers, sub.topic_name))
        return sub

    # -- the stream table's publishers and subscriptions --------------------------------
    def in_run(self, role: str) -> bool:
        """Whether the node ``role`` takes part in this run (the commander and the recorder
        are optional: ``with_commander``, ``record``)."""
        if role == "commander":
            return bool(getattr(self, "with_commander", True))
        if role == "recorder":
            return bool(getattr(self, "record", True))
        return True

    def publisher_for(self, stream: Stream) -> "RawPublisher":
        """This node's publisher of ``stream`` (a row of ``crazyflie_sil.streams``): latched,
        or a stream publisher that waits for each of its consumers in the run (and the
        recorder, when recording)."""
        if stream.latched:
            return self.latched_publisher(stream.topic)
        need = sum(1 for r in stream.consumers if r != self.NODE_NAME and self.in_run(r))
        record = bool(getattr(self, "record", False)) and stream.recorded
        return self.stream_publisher(wire.msg_class(stream.msgtype), stream.topic, need, record)

    def subscription_for(self, stream: Stream, callback: Callable[[Any], None],
                         raw: bool = True) -> Any:
        """A subscription to ``stream``: a stream input waits for its producer's writer
        when that node is in the run; a latched one (``raw`` or typed) does not wait."""
        cls = wire.msg_class(stream.msgtype)
        if stream.latched:
            return self.create_subscription(cls, stream.topic, callback, wire.LATCHED_QOS,
                                            raw=raw)
        return self.stream_subscription(cls, stream.topic, callback,
                                        1 if self.in_run(stream.producer) else 0)

    def gate_open(self) -> bool:
        """True once both ends of every handshake are matched (then it stays True).

        Both: a reliable volatile writer delivers only to readers it has matched, *and* a
        reader drops what was published before it matched the writer. Each node checks its
        own writers (readers matched) and its own readers (writers matched); on opening it
        announces itself on ``graph/ready``, and the plant starts only when every node of the
        run has done so.
        """
        if not self._gate_open:
            self._gate_open = (
                all(p.get_subscription_count() >= n for p, n, _ in self._required)
                and all(s.get_publisher_count() >= n for s, n, _ in self._inputs))
            if self._gate_open and self._ready_pub is not None:
                self._ready_pub.publish(String(data=wire.dumps(
                    {"role": self.NODE_NAME, "node": self.get_fully_qualified_name(),
                     "run": self.run_id})))
                if self._ready_timer is not None:
                    self._ready_timer.cancel()
        return self._gate_open

    def may_run(self) -> bool:
        """True when this node may act on its inputs: its handshake is matched
        (:meth:`gate_open`) and, if it has a ``run_id``, the plant of the same run has said
        it is running. A node of another run on the same graph (a user who joined a domain
        on purpose, or a stray node) then never answers this run's plant; it sees the foreign
        plant's status and refuses (exit 3) instead. Held inputs are not lost: the plant
        re-sends t_0 until the first command comes back."""
        return self.gate_open() and (not self.run_id or self._run_seen)

    # -- the inputs' watchdog ----------------------------------------------------------
    def note_input(self, announce: bool = True) -> None:
        """An input of the run arrived: restart the silence clock. The first one starts
        this node's run (``announce``: and says so, :meth:`announce_running`)."""
        self._last_input = time.monotonic()
        if not self._started:
            self._started = True
            if announce:
                self.announce_running()

    def input_overdue(self) -> float | None:
        """The silence limit (2·``timeout_s`` + 1 s, wall clock) once this node's run has
        started, is not over, and no input came for that long — a peer upstream is gone;
        else None."""
        limit = 2 * getattr(self, "timeout_s", 10.0) + 1.0
        if (self._started and self.run_end is None
                and time.monotonic() - self._last_input > limit):
            return limit
        return None

    def announce_running(self) -> None:
        """Say on ``graph/ready`` that this node is in a run (call on its first tick).

        The topic is latched with a deep history, so a plant started later in this namespace
        receives this with the node's ready message — it cannot start without those — and
        refuses to run: a second simulation is detected by what the peers say, not by the
        race of discovering the first plant's writers.
        """
        if self._ready_pub is not None:
            self._ready_pub.publish(String(data=wire.dumps(
                {"role": self.NODE_NAME, "node": self.get_fully_qualified_name(),
                 "run": self.run_id, "state": "running"})))

    def announce_ready(self) -> None:
        """Publish on ``graph/ready`` (latched) when the gate opens; check it until then."""
        self._ready_pub = self.create_publisher(String, wire.READY, wire.LATCHED_QOS)
        self._ready_timer = self.steady_timer(HOUSEKEEPING_PERIOD_S, self.gate_open)

    def unmatched(self) -> list[str]:
        """Topics still short of readers or writers, for the message of a start-up timeout."""
        return ([f"{name} ({p.get_subscription_count()}/{n} readers)"
                 for p, n, name in self._required if p.get_subscription_count() < n]
                + [f"{name} ({s.get_publisher_count()}/{n} writers)"
                   for s, n, name in self._inputs if s.get_publisher_count() < n])

    def send_json(self, pub: "RawPublisher", data: dict[str, Any]) -> None:
        pub.send_text(wire.dumps(data))

    # -- house-keeping --------------------------------------------------------------------
    def steady_timer(self, period_s: float, callback: Callable[[], None]) -> Any:
        """A wall-clock (steady) timer: never sim time, so a clock jump cannot skip it."""
        return self.create_timer(period_s, callback, clock=self._timer_clock)

    def fail(self, message: str, code: int = 1) -> None:
        """End this node with an error the user can act on (it names the missing topic)."""
        if not self.finished:
            self.get_logger().error(message)
            self.error = message
            self.exit_code = code
            self.finished = True

    def request_stop(self, reason: str) -> None:
        """Ctrl-C / SIGTERM (or the in-process launcher): end soon and cleanly."""
        self.finished = True

    def on_blocked(self, exc: PublishBlocked) -> None:
        """A publisher of this node stayed blocked (see :class:`PublishBlocked`)."""
        self.fail(str(exc))

    def owns(self, topic: str) -> bool:
        return any(o.topic == topic for o in self._outputs)

    def linger(self, timeout_s: float = 2.0) -> None:
        """Before exiting: wait until the recorder has our messages, at most ``timeout_s``.

        Done when every output is acknowledged, or its reader count dropped below what it
        needed — the recorder leaves first, as soon as it has everything it expects — or it
        has no reader left. (Acknowledgements come with DDS heartbeats, lazily; the recorder
        leaving is the quick signal.)
        """
        from rclpy.duration import Duration

        if not getattr(self, "record", False):
            return
        need = {id(p): n for p, n, _ in self._required}
        now = Duration(seconds=0)
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            gone = any(p.get_subscription_count() < n for p, n, _ in self._required)
            if all((gone or o.pub.get_subscription_count() == 0) if id(o.pub) not in need
                   else o.pub.get_subscription_count() < need[id(o.pub)]
                   or o.pub.wait_for_all_acked(now) for o in self._outputs):
                return
            time.sleep(0.01)

    def close(self) -> None:
        """Release files etc.; safe to call twice (the recorder closes its bag here)."""

    def report(self) -> dict[str, Any]:
        """What the process prints on exit (and the in-process launcher reads directly)."""
        return {"node": self.get_name(), "namespace": self.get_namespace(),
                "exit_code": self.exit_code, "error": self.error,
                "published": dict(self.published)}

    # -- helpers --------------------------------------------------------------------------
    def subscribe_plant_status(self) -> None:
        """The plant's latched run state: every other node ends when the plant has ended."""
        self.create_subscription(String, wire.PLANT_STATUS, self._on_plant_status,
                                 wire.LATCHED_QOS)

    def _on_plant_status(self, msg: String) -> None:
        try:
            status = json.loads(msg.data)
        except ValueError:
            return
        if not isinstance(status, dict) or not self.check_run(status):
            return
        if status.get("state") == "ended" and self.run_end is None:
            self.run_end = status
            self.on_run_end(status)

    def check_run(self, status: dict[str, Any]) -> bool:
        """Whether a ``plant/status`` message is of this node's run. One of another run
        (another ``run_id``) before this node's own plant started makes it refuse (exit 3);
        the first ``running`` of its own run opens :meth:`may_run`."""
        run = str(status.get("run", ""))
        if self.run_id and run != self.run_id:
            if not self._run_seen:
                self.fail(f"the plant on this graph flies run {run or '(no run id)'!r}, not "
                          f"this node's run {self.run_id!r}: refusing to join it (start "
                          "the nodes of one run with the same run_id, or in a ROS domain "
                          "of their own)", EXIT_REFUSED)
            return False
        if status.get("state") == "running" and not self._run_seen:
            self._run_seen = True
            self.on_run_seen()
        return True

    def on_run_seen(self) -> None:
        """The plant of this node's run has started: act on inputs held back until now."""

    def on_run_end(self, status: dict[str, Any]) -> None:
        """The plant has ended the run; by default this node is done too."""
        self.finished = True


def make_executor(kind: str, context: Context) -> Executor:
    """``events`` (rclpy.experimental.EventsExecutor, ~5× faster) or ``single``."""
    if kind == "events":
        from rclpy.experimental import EventsExecutor

        return EventsExecutor(context=context)
    if kind == "single":
        return SingleThreadedExecutor(context=context)
    raise ConfigError("executor", f"must be 'events' or 'single', got {kind!r}")


class Signals:
    """SIGINT/SIGTERM → a flag, and a wake-up of the spinning executor (main thread only).

    Why the wake-up: ``EventsExecutor.spin_until_future_complete(timeout_sec=…)`` does not
    return on its timeout while events keep arriving (a running flight), so a flag checked
    between spins would only be seen at the end of the run. The handler completes the
    future being spun on instead.
    """

    def __init__(self) -> None:
        self.caught: list[int] = []
        self.wake: Callable[[], None] | None = None
        self._old: dict[int, Any] = {}

    def __enter__(self) -> "Signals":
        if threading.current_thread() is threading.main_thread():
            for s in (signal.SIGINT, signal.SIGTERM):
                self._old[s] = signal.signal(s, self._on)
        return self

    def _on(self, signum: int, _frame: object) -> None:
        self.caught.append(signum)
        if self.wake is not None:
            self.wake()

    def __exit__(self, *exc: object) -> None:
        for s, h in self._old.items():
            signal.signal(s, h)
        self._old.clear()

    @property
    def name(self) -> str:
        return signal.Signals(self.caught[0]).name if self.caught else ""


def spin_until(executor: Executor, nodes: Sequence[SimNode], signals: Signals,
               after_end_s: float | None = None) -> None:
    """Spin until every node is finished; a caught signal asks each node to stop.

    ``spin_until_future_complete`` keeps the event loop in C++ between callbacks
    (``spin_once`` per event costs a Python round trip each); the future completes when the
    last node finishes or a signal arrives. ``after_end_s``: once the plant (by convention
    ``nodes[-1]``) has finished, wait at most that long for the others.
    """
    stopping = False
    ended_at: float | None = None
    try:
        while not all(n.finished for n in nodes):
            if signals.caught and not stopping:
                stopping = True
                for n in nodes:
                    n.request_stop(signals.name)
                continue
            wake = Future()

            def complete(w: Future = wake) -> None:
                if not w.done():
                    w.set_result(True)

            def check(w: Future = wake) -> None:
                if all(n.finished for n in nodes):
                    complete(w)

            for n in nodes:
                n.on_finished = check
            signals.wake = complete
            if signals.caught and not stopping:
                continue  # a signal arrived while the future was being set up
            try:
                executor.spin_until_future_complete(wake, timeout_sec=0.1)
            except PublishBlocked as exc:
                owner = next((n for n in nodes if n.owns(exc.topic)), nodes[-1])
                owner.on_blocked(exc)
            if after_end_s is not None and nodes[-1].finished:
                if ended_at is None:
                    ended_at = time.monotonic()
                elif time.monotonic() - ended_at > after_end_s:
                    break  # a node that never saw the end: stop waiting for it
    finally:
        signals.wake = None
        for n in nodes:
            n.on_finished = None


def main_for(node_cls: type[SimNode], argv: Sequence[str] | None = None) -> int:
    """Run one node in this process until the run ends; the body of every node's ``main()``.

    rclpy's own signal handlers are off (design.md §8): SIGINT/SIGTERM set a flag and wake
    the spin loop (:class:`Signals`), which asks the node to stop; files are closed in
    ``finally``, and one JSON line with the node's report goes to stdout.
    Exit codes: 0 done, 1 the run failed (the message names the missing input), 2 bad
    parameter, 3 refused (a second plant, or a plant of another ``run_id``), 130/143
    interrupted.
    """
    args = list(sys.argv if argv is None else argv)
    parser = argparse.ArgumentParser(prog=f"crazyflie_sil {node_cls.NODE_NAME}",
                                     description=(node_cls.__doc__ or "").split("\n")[0])
    parser.add_argument("--executor", choices=("events", "single"), default="events",
                        help="rclpy executor (default: events)")
    from rclpy.impl.implementation_singleton import rclpy_implementation

    from crazyflie_sil.nodes.params import check_parameter_names

    context = Context()
    try:  # a malformed --params-file or -p: one line naming it, not rcl's traceback
        opts = parser.parse_args(remove_ros_args(args)[1:])
        rclpy.init(args=args, context=context, signal_handler_options=SignalHandlerOptions.NO)
    except rclpy_implementation.RCLError as exc:
        print(f"{node_cls.NODE_NAME}: bad ROS arguments: {str(exc).splitlines()[0]}",
              file=sys.stderr)
        return 2
    signals = Signals().__enter__()
    node: SimNode | None = None
    executor: Executor | None = None
    try:
        try:
            node = node_cls(context=context)
            check_parameter_names(node)
        except ConfigError as exc:
            print(f"{node_cls.NODE_NAME}: bad parameter: {exc}", file=sys.stderr)
            return 2
        executor = make_executor(opts.executor, context)
        executor.add_node(node)
        spin_until(executor, [node], signals)
        node.linger()
        code = node.exit_code
        if signals.caught:
            code = 128 + signals.caught[0]
        return code
    finally:
        if node is not None:
            try:
                node.close()
            finally:
                print(RESULT_PREFIX + json.dumps(node.report()), flush=True)
                if executor is not None:
                    executor.remove_node(node)
                node.destroy_node()
        if executor is not None:
            executor.shutdown(timeout_sec=1.0)
        if context.ok():
            rclpy.shutdown(context=context)
        signals.__exit__()
