"""Are two bags the same recording? Message by message: topic, log time, CDR bytes, in order.

Why: a refactor of the recording path must leave every bag's content as it was, while the
MCAP file itself may legitimately change (channel ids, chunk boundaries, a topic added).
This reads both files with the reference ``mcap`` reader (not the project's own bag code,
which is what is under test), walks their messages in file order side by side and reports
the first difference. ``--ignore`` leaves out topics one of them is expected to add.

    python bench/bagdiff.py BAG_A BAG_B [--ignore /cf1/controller/thrust] [--payload-only]

Exit 0 if equal, 1 with the differences printed. ``--payload-only`` skips comparing the
channels' message types (when one side renamed a type on purpose).
"""

from __future__ import annotations

import argparse
import itertools
import sys
from collections.abc import Iterable, Iterator
from pathlib import Path

__all__ = ["bag_differences", "main"]


def _mcap_file(path: Path) -> Path:
    path = Path(path)
    if path.is_dir():
        files = sorted(path.glob("*.mcap"))
        if len(files) != 1:
            raise FileNotFoundError(f"{path}: expected one .mcap file, found {len(files)}")
        return files[0]
    return path


def _messages(path: Path, ignore: set[str]) -> Iterator[tuple[str, str, int, int, bytes]]:
    from mcap.reader import make_reader

    with open(_mcap_file(path), "rb") as f:
        reader = make_reader(f)
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            if channel.topic in ignore:
                continue
            yield (channel.topic, schema.name if schema else "", message.log_time,
                   message.publish_time, bytes(message.data))


def bag_differences(bag_a: Path | str, bag_b: Path | str, ignore: Iterable[str] = (),
                    check_types: bool = True, limit: int = 5) -> list[str]:
    """Differences between two bags' message sequences (``[]`` if equal), at most ``limit``.

    Compared per message, in file order: topic, message type, log time, publish time and
    the CDR bytes. Topics in ``ignore`` are left out on both sides.
    """
    skip = set(ignore)
    out: list[str] = []
    n = 0
    for n, (a, b) in enumerate(itertools.zip_longest(_messages(Path(bag_a), skip),
                                                     _messages(Path(bag_b), skip))):
        if a == b:
            continue
        if a is None or b is None:
            extra = (b if a is None else a)
            out.append(f"message {n}: only in {'B' if a is None else 'A'}: {extra[0]} at "
                       f"{extra[2]} ns (and what follows)")
            return out
        what = []
        if a[0] != b[0]:
            what.append(f"topic {a[0]} vs {b[0]}")
        if check_types and a[1] != b[1]:
            what.append(f"type {a[1]} vs {b[1]}")
        if a[2] != b[2] or a[3] != b[3]:
            what.append(f"time {a[2]}/{a[3]} vs {b[2]}/{b[3]}")
        if a[4] != b[4]:
            first = next((i for i, (x, y) in enumerate(zip(a[4], b[4], strict=False))
                          if x != y), min(len(a[4]), len(b[4])))
            what.append(f"bytes differ from byte {first} (sizes {len(a[4])}, {len(b[4])})")
        if what:
            out.append(f"message {n} ({a[0]} at {a[2]} ns): " + "; ".join(what))
            if len(out) >= limit:
                return out
    if not out and n == 0:
        out.append("no messages in either bag")
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("bag_a", type=Path)
    p.add_argument("bag_b", type=Path)
    p.add_argument("--ignore", action="append", default=[], metavar="TOPIC",
                   help="leave this topic out on both sides (repeatable)")
    p.add_argument("--payload-only", action="store_true", help="do not compare types")
    args = p.parse_args(argv)
    diffs = bag_differences(args.bag_a, args.bag_b, args.ignore, not args.payload_only)
    for d in diffs:
        print(d)
    if not diffs:
        print(f"equal: {args.bag_a} and {args.bag_b}"
              + (f" (ignoring {', '.join(args.ignore)})" if args.ignore else ""))
    return 1 if diffs else 0


if __name__ == "__main__":
    sys.exit(main())
