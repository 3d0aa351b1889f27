"""The ``recorder`` node: every topic of the run into a rosbag2/MCAP bag, wrapping
:class:`crazyflie_sil.bag.writer.BagWriter`.

Raw (``raw=True``), reliable, keep-all subscriptions hand the CDR bytes to the writer
without deserialising them, with the log time read from the bytes: the header stamp (or the
Clock) right after the 4-byte encapsulation header. Per message they are only appended to a
list; each flush hands a topic's block to ``BagWriter.write_many`` (one ``(N, size)`` array;
``BagWriter.write`` for a block of mixed sizes), which costs a fraction of a ``write`` call
per message. The JSON status strings
have no header; their log time is the tick in their ``t`` field (the latest sim time seen if
they have none). The bag also carries the run record (``crazyflie_sil/msg/RunRecord``) at the
start and the end, with the full parameters, seed, variant, profile, plan, version and result.

This node announces itself on ``graph/ready`` once each of its readers has matched the
writers of the run (the recorder-ready handshake); the plant does not start before, the
other nodes hold their first message until the recorder's readers are matched, and keep-all
writers hold every sample until it has it — so the counts in the bag are the counts
published. (``graph/ready`` itself, start-up plumbing, is not recorded.) The bag is
flushed every ``flush_period_s`` wall seconds and every 0.5 s of sim time, so a SIGKILL loses
at most about that (``crazyflie_sil.bag.salvage`` recovers the rest), and closed on the normal
end, on Ctrl-C and on SIGTERM. The run is over when the plant says so and everything the
plant's end status implies has arrived (or nothing more came for ``quiet_s``).
"""

import json
import struct
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from crazyflie_sil.bag.runrecord import encode_run_record
from crazyflie_sil.bag.writer import BagWriter, qos_profile
from crazyflie_sil.errors import ConfigError
from crazyflie_sil.flight.sequence import SequencePlan
from crazyflie_sil.flight.status import Status, run_status
from crazyflie_sil.nodes import wire
from crazyflie_sil.nodes.base import HOUSEKEEPING_PERIOD_S, SimNode, main_for
from crazyflie_sil.nodes.params import declare, declare_common, declare_run_config
from crazyflie_sil.sim.fast import RunResult
from crazyflie_sil.sim.recording import bag_custom_data, run_record_fields
from crazyflie_sil.sim.timing import timing
from crazyflie_sil.streams import POSITION_TICK, STREAMS, STRING, TICK, Stream

_U32 = struct.Struct("<I")
_STREAM_QOS_TEXT = qos_profile("reliable", "volatile", "keep_all", 1000)
_LATCHED_QOS_TEXT = qos_profile("reliable", "transient_local", "keep_last", 100)

def recorded(sequence: bool) -> tuple[Stream, ...]:
    """What the recorder subscribes to: every recorded stream of the graph for a waypoint or
    a ``sequence`` plan, in the table's order (the run record it writes itself goes last)."""
    return tuple(s for s in STREAMS.recorded(graph=True, sequence=sequence)
                 if s.producer != "recorder")


def _counted(streams: tuple[Stream, ...]) -> tuple[tuple[str, ...], ...]:
    """The counts the plant's end status implies: its own streams as published, the others
    one per tick or per position tick (a sequence plan's events: one per command the
    commander says it sent, in ``expected``)."""
    return (tuple(s.topic for s in streams if s.per_tick and s.producer == "plant"),
            tuple(s.topic for s in streams if s.rate == TICK and s.producer != "plant"),
            tuple(s.topic for s in streams if s.rate == POSITION_TICK))


_FLUSH_SIM_NS = 500_000_000


def _string_of(data: bytes) -> str:
    (n,) = _U32.unpack_from(data, 4)
    return bytes(data[8:8 + n - 1]).decode("utf-8", "replace")


class RecorderNode(SimNode):
    """Recorder node: the run's bag (rosbag2 directory, MCAP, metadata v9)."""

    NODE_NAME = "recorder"

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__(**node_kwargs)
        _, self.with_commander, self.timeout_s = declare_common(self)
        self.cfg, self.plan = declare_run_config(self)
        out = declare(self, "out", "", "bag directory to write (must not exist, or be empty)")
        self.flush_period_s = declare(self, "flush_period_s", 0.25,
                                      "wall s between flushes (what a SIGKILL can lose)",
                                      lo=0.01, hi=60.0)
        self.quiet_s = declare(self, "quiet_s", 0.5, "wall s without messages after the "
                               "plant's end before the bag is closed anyway", lo=0.0, hi=60.0)
        if not out:
            raise ConfigError("out", "the bag directory is required (-p out:=<dir>)")
        self.timing = timing(self.cfg.vehicle.dt)
        self.dt = self.timing.dt
        self.dt_ns = self.timing.dt_ns
        self.path = Path(out)
        try:
            self.writer = BagWriter(self.path, custom_data=bag_custom_data(self.cfg, self.plan))
        except (FileExistsError, OSError) as exc:
            raise ConfigError("out", str(exc)) from exc
        self._closed = False
        self.counts: dict[str, int] = {}
        self._ids: dict[str, int] = {}
        self.streams = recorded(isinstance(self.plan, SequencePlan))
        self._counted = _counted(self.streams)
        ns_topics = {s.topic: self.resolve_topic_name(s.topic) for s in self.streams}
        self.topic_names = ns_topics
        for s in self.streams:
            name = ns_topics[s.topic]
            tid = self.writer.add_topic(name, s.msgtype,
                                        _LATCHED_QOS_TEXT if s.latched else _STREAM_QOS_TEXT)
            self._ids[s.topic] = tid
            self.counts[name] = 0
        self.run_record_id = self.writer.add_topic(self.resolve_topic_name(wire.RUN_RECORD),
                                                   "crazyflie_sil/msg/RunRecord",
                                                   _LATCHED_QOS_TEXT)
        self.writer.write(self.run_record_id, 0, encode_run_record(
            **run_record_fields(self.cfg, self.plan, "start")))
        self.writer.flush()
        self.latest_t = 0
        self._next_flush_t = _FLUSH_SIM_NS
        self._last_flush = time.monotonic()
        self._last_msg = time.monotonic()
        self._started = False
        self.end_status: dict[str, Any] | None = None
        self.result: dict[str, Any] | None = None
        self._stop_at: float | None = None
        self._stop_reason = ""
        self._pending: dict[str, tuple[list[int], list[bytes]]] = {}
        self.summary: dict[str, Any] | None = None
        for s in self.streams:
            # a latched one matching late is harmless: the writer keeps its history for us
            self.subscription_for(s, self._json_cb(s.topic) if s.msgtype == STRING
                                  else self._stamped_cb(s.topic))
        self.announce_ready()
        self.steady_timer(HOUSEKEEPING_PERIOD_S, self._housekeeping)

    # -- receiving ------------------------------------------------------------------------
    def _stamped_cb(self, rel: str) -> Any:
        """The per-message path: read the stamp, append; nothing else (it runs ~10× a tick).

        Messages are handed to the writer in blocks at each flush (``write_many`` of one
        ``(N, size)`` array per topic and size), which costs far less than one ``write``
        per message; counts are the lengths of these blocks plus what was flushed before.
        """
        times: list[int] = []
        datas: list[bytes] = []
        self._pending[rel] = (times, datas)
        stamp = wire.STAMP.unpack_from
        ns = 1_000_000_000
        t_append = times.append
        d_append = datas.append

        if rel != wire.GT_ODOM:
            def on_message(data: bytes) -> None:
                sec, nsec = stamp(data, 4)
                t_append(sec * ns + nsec)
                d_append(data)

            return on_message

        def on_truth(data: bytes) -> None:
            sec, nsec = stamp(data, 4)
            t = sec * ns + nsec
            t_append(t)
            d_append(data)
            self._started = True
            self._last_msg = time.monotonic()
            if t > self.latest_t:
                self.latest_t = t
                if t >= self._next_flush_t:
                    self._next_flush_t = (t // _FLUSH_SIM_NS + 1) * _FLUSH_SIM_NS
                    self._flush()

        return on_truth

    def _drain(self) -> None:
        """Move the pending blocks into the writer (grouped by message size)."""
        for rel, (times, datas) in self._pending.items():
            n = len(datas)
            if not n:
                continue
            tid = self._ids[rel]
            t_block = times[:n]
            d_block = datas[:n]
            del times[:n]
            del datas[:n]
            self.counts[self.topic_names[rel]] += n
            size = len(d_block[0])
            if all(len(d) == size for d in d_block):
                rows = np.frombuffer(b"".join(d_block), np.uint8).reshape(n, size)
                self.writer.write_many(tid, np.asarray(t_block, np.int64), rows)
            else:
                for t, d in zip(t_block, d_block, strict=True):
                    self.writer.write(tid, t, d)

    def _json_cb(self, rel: str) -> Any:
        tid = self._ids[rel]
        name = self.topic_names[rel]

        def on_message(data: bytes) -> None:
            text = _string_of(data)
            try:
                parsed = json.loads(text)
            except ValueError:
                parsed = {}
            if not isinstance(parsed, dict):
                parsed = {}
            if rel == wire.PLANT_STATUS and not self.check_run(parsed):
                return  # another run's plant: refused (check_run), not recorded
            t = self.latest_t
            if isinstance(parsed.get("t"), (int, float)):
                t = int(round(parsed["t"] / self.dt)) * self.dt_ns
            self.writer.write(tid, max(t, 0), data)
            self.counts[name] += 1
            self._last_msg = time.monotonic()
            if rel == wire.PLANT_STATUS and parsed.get("state") == "ended":
                self.end_status = parsed
            elif rel == wire.FLIGHT_RESULT:
                self.result = parsed

        return on_message

    # -- ending ---------------------------------------------------------------------------
    def expected(self) -> dict[str, int] | None:
        """Counts the plant's end status implies (None before the end)."""
        end = self.end_status
        if end is None:
            return None
        published = end.get("published", {})
        exp = {}
        plant_topics, per_tick, per_position_tick = self._counted
        for rel in plant_topics:
            name = self.topic_names[rel]
            exp[name] = int(published.get(name, 0))
        ticks = exp[self.topic_names[wire.GT_ODOM]] - int(end.get("resends", 0))
        for rel in per_tick:
            exp[self.topic_names[rel]] = ticks
        first, period = self.timing.first_position_tick, self.timing.position_period
        n_pos = max(0, (ticks - 1 - first) // period + 1)  # position ticks among 0 … ticks−1
        for rel in per_position_tick:
            exp[self.topic_names[rel]] = n_pos
        if STREAMS.events.topic in self.topic_names and self.result is not None:
            exp[self.topic_names[STREAMS.events.topic]] = int(self.result.get("commands", 0))
        return exp

    def complete(self) -> bool:
        exp = self.expected()
        if exp is None:
            return False
        if self.with_commander and self.result is None:
            return False
        return all(self.received(k) >= v for k, v in exp.items())

    def _housekeeping(self) -> None:
        now = time.monotonic()
        if now - self._last_flush >= self.flush_period_s:
            self._flush()
        if self.finished:
            return
        if self._stop_at is not None:
            if now >= self._stop_at:
                self.finished = True
            return
        if self.end_status is not None:
            if self.complete():
                self.finished = True
            elif now - self._last_msg > self.quiet_s:
                exp = self.expected() or {}
                short = {k: (self.received(k), v) for k, v in exp.items()
                         if self.received(k) < v}
                if short or (self.with_commander and self.result is None):
                    self.get_logger().warning(
                        f"closing the bag {self.quiet_s:g} s after the plant's end with "
                        f"messages missing (have, expected): {short}"
                        + ("; no flight_result" if self.result is None else ""))
                self.finished = True
        elif self._started and now - self._last_msg > 2 * self.timeout_s + 1.0:
            self.fail(f"no messages for {2 * self.timeout_s + 1.0:g} s (wall clock) and no "
                      f"end from the plant: closing the bag {self.path}")

    def _flush(self) -> None:
        if not self._closed:
            self._drain()
            self.writer.flush()
            self._last_flush = time.monotonic()

    def received(self, name: str) -> int:
        """Messages received on a topic so far (written or pending)."""
        for rel, (_, datas) in self._pending.items():
            if self.topic_names[rel] == name:
                return self.counts[name] + len(datas)
        return self.counts.get(name, 0)

    def request_stop(self, reason: str) -> None:
        """Ctrl-C/SIGTERM: take what is already on its way (0.3 s), then close."""
        if self._stop_at is None:
            self._stop_reason = reason
            self._stop_at = time.monotonic() + 0.3

    def run_summary(self) -> dict[str, Any]:
        """The result for the end RunRecord: the fast path's ``RunResult.to_dict()`` form."""
        end = self.end_status or {}
        res = self.result or {}
        k = int(end.get("tick", self.latest_t // self.dt_ns))
        status = run_status(res, end, Status.INTERRUPTED if self._stop_at is not None
                            else Status.ABORTED)
        reason = str(res.get("reason") or end.get("reason") or
                     (f"{self._stop_reason} received" if self._stop_reason else self.error))
        result = RunResult(status=status, flight_time=res.get("flight_time"),
                           waypoints=list(res.get("waypoints") or []), ticks=k + 1,
                           sim_time=k * self.dt, wall_time=float(end.get("wall_time", 0.0)),
                           reason=reason, bag=self.path)
        return result.to_dict()

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        summary = self.run_summary()
        self.summary = summary
        k = int(round(summary["sim_time"] / self.dt))
        try:
            self._drain()
            self.writer.write(self.run_record_id, k * self.dt_ns, encode_run_record(
                **run_record_fields(self.cfg, self.plan, "end", summary)))
        finally:
            self.writer.close({"crazyflie_sil.status": str(summary["status"])})

    def report(self) -> dict[str, Any]:
        out = super().report()
        out["bag"] = str(self.path)
        out["counts"] = dict(self.writer.counts)
        out["summary"] = self.summary
        return out


def main(argv: list[str] | None = None) -> int:
    """Entry point ``recorder = crazyflie_sil.nodes.recorder:main``."""
    return main_for(RecorderNode, argv)


if __name__ == "__main__":
    sys.exit(main())
