"""Helpers for testing the node graph: a domain of one's own, spinning until a condition, the
sockets a process has bound, and comparing the streams of two bags by decoded value.

Why here and not in ``test/``: the same checks are useful to anyone who embeds the nodes (a
CI job of a downstream package, a benchmark), and they need rclpy, which only ``nodes/`` may
import.
"""

import contextlib
import fcntl
import os
import socket
import struct
import time
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import rclpy
from rclpy.context import Context
from rclpy.executors import Executor
from rclpy.signals import SignalHandlerOptions

from crazyflie_sil.domains import DOMAIN_POOL, claim_domain

DOMAIN_RANGE = DOMAIN_POOL
"""Domain ids handed out to tests and runs (:mod:`crazyflie_sil.domains`; the suite-wide
conftest uses 100–199 for its own)."""
private_domain = claim_domain
"""A domain id no other test or run holds, while the block runs (:func:`claim_domain`)."""


@contextlib.contextmanager
def ros_context(domain_id: int) -> Iterator[Context]:
    """An initialised rclpy Context on ``domain_id`` (no signal handlers), shut down after."""
    context = Context()
    rclpy.init(context=context, domain_id=domain_id,
               signal_handler_options=SignalHandlerOptions.NO)
    try:
        yield context
    finally:
        destroy_nodes(context)
        if context.ok():
            rclpy.shutdown(context=context)


def destroy_nodes(context: Context) -> None:
    """Destroy every node still alive in ``context``: the DDS participant (and its latched
    samples) lives until the last node is gone, whatever ``rclpy.shutdown`` says."""
    import gc

    from rclpy.node import Node

    for obj in gc.get_objects():
        # type(), not isinstance(): isinstance reads __class__, which a weakref.proxy to a
        # dead object (numba leaves some after compiling) answers with ReferenceError
        if issubclass(type(obj), Node) and obj.context is context:
            try:
                obj.destroy_node()
            except Exception:  # noqa: BLE001 - already destroyed
                pass


def spin_until(executor: Executor, condition: Callable[[], bool], timeout_s: float = 10.0,
               what: str = "condition") -> None:
    """Spin until ``condition()`` holds; AssertionError naming ``what`` after ``timeout_s``.

    The deadline is a failure bound, not a synchronisation: the condition is what the test
    waits for.
    """
    deadline = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out after {timeout_s:g} s waiting for {what}")
        executor.spin_once(timeout_sec=0.05)


# -- sockets ----------------------------------------------------------------------------
def _inodes(pid: int) -> set[str]:
    out = set()
    fd_dir = Path(f"/proc/{pid}/fd")
    try:
        entries = list(fd_dir.iterdir())
    except OSError:
        return out
    for fd in entries:
        try:
            target = os.readlink(fd)
        except OSError:
            continue
        if target.startswith("socket:["):
            out.add(target[8:-1])
    return out


def _addr(hex_addr: str, v6: bool) -> str:
    ip_hex, _port = hex_addr.split(":")
    raw = bytes.fromhex(ip_hex)
    if v6:
        raw = b"".join(struct.pack("<I", w) for w in struct.unpack(">4I", raw))
        return socket.inet_ntop(socket.AF_INET6, raw)
    return socket.inet_ntop(socket.AF_INET, raw[::-1])


def bound_addresses(pid: int) -> list[tuple[str, str, int]]:
    """(protocol, local address, port) of every UDP/TCP socket process ``pid`` holds."""
    inodes = _inodes(pid)
    found = []
    for proto in ("udp", "udp6", "tcp", "tcp6"):
        try:
            lines = Path(f"/proc/{pid}/net/{proto}").read_text().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            parts = line.split()
            if len(parts) > 9 and parts[9] in inodes:
                addr = _addr(parts[1], proto.endswith("6"))
                found.append((proto, addr, int(parts[1].split(":")[1], 16)))
    return found


def is_loopback(address: str) -> bool:
    return address.startswith("127.") or address in ("::1", "::ffff:127.0.0.1") \
        or address.startswith("::ffff:127.")


def non_loopback(pids: Sequence[int]) -> list[tuple[int, str, str, int]]:
    """Sockets of ``pids`` bound to anything but loopback (0.0.0.0 included)."""
    return [(pid, proto, addr, port) for pid in pids
            for proto, addr, port in bound_addresses(pid) if not is_loopback(addr)]


def remove_stale_shm(older_than_s: float = 5.0) -> list[str]:
    """Delete Fast DDS shared-memory files left by killed processes; return their names.

    A live participant holds an exclusive ``flock`` on ``<segment>_el`` (checked in
    ``/proc/locks``); a segment whose lock can be taken belongs to a dead process. Only
    files older than ``older_than_s`` are considered, so a segment being created right now
    is never touched.
    """
    removed = []
    now = time.time()
    for lock in Path("/dev/shm").glob("fastdds_*_el"):
        try:
            if now - lock.stat().st_mtime < older_than_s:
                continue
            with open(lock, "rb") as f:
                try:
                    fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
                except OSError:
                    continue  # held: its owner is alive
                segment = lock.with_name(lock.name[:-3])
                for path in (segment, lock):
                    with contextlib.suppress(OSError):
                        path.unlink()
                        removed.append(path.name)
        except OSError:
            continue
    return removed


# -- bags -------------------------------------------------------------------------------
def stream_differences(bag_a: Path, bag_b: Path, topics: Sequence[str],
                       dedupe: bool = True) -> dict[str, str]:
    """Topics whose decoded streams differ between two bags (``{}`` if all equal).

    Values are compared decoded, never as raw bytes (rclpy leaves CDR padding
    uninitialised). ``dedupe`` drops repeated stamps (the plant's re-sent t_0, if any).
    """
    from crazyflie_sil.bag.reader import read_topic_arrays

    out = {}
    for topic in topics:
        a, b = read_topic_arrays(bag_a, topic), read_topic_arrays(bag_b, topic)
        if dedupe:
            a, b = _dedupe(a), _dedupe(b)
        for key in sorted(set(a) | set(b)):
            va, vb = a.get(key), b.get(key)
            if key == "messages":
                same = [_plain(m) for m in va or []] == [_plain(m) for m in vb or []]
            elif isinstance(va, np.ndarray) and isinstance(vb, np.ndarray):
                same = va.shape == vb.shape and bool(np.array_equal(va, vb))
            else:
                same = va == vb
            if not same:
                out[topic] = f"field {key!r} differs"
                break
    return out


def _plain(msg: Any) -> Any:
    """A decoded message as nested tuples of values (each reader makes its own classes)."""
    import dataclasses

    if dataclasses.is_dataclass(msg):
        return tuple(_plain(getattr(msg, f.name)) for f in dataclasses.fields(msg))
    if isinstance(msg, np.ndarray):
        return tuple(msg.tolist())
    if isinstance(msg, (list, tuple)):
        return tuple(_plain(m) for m in msg)
    return msg


def _dedupe(arrays: dict[str, Any]) -> dict[str, Any]:
    stamps = arrays.get("stamp", arrays.get("clock"))
    if not isinstance(stamps, np.ndarray) or len(stamps) == 0:
        return arrays
    _, first = np.unique(stamps, return_index=True)
    if len(first) == len(stamps):
        return arrays
    keep = np.sort(first)
    return {k: (v[keep] if isinstance(v, np.ndarray) and len(v) == len(stamps) else v)
            for k, v in arrays.items()}
