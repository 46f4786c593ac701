#!/usr/bin/env python3
"""Checks a ROS 2 MCAP file as the arslrm export writes it, with the reference
readers (PyPI `mcap`, `mcap-ros2-support`): profile `ros2`, every schema
`ros2msg` and every channel `cdr`; chunk and data CRCs valid, and the indexed
read (through the summary) finds the same messages as a linear one; every
message decodes and re-encodes to the same bytes (mcap_ros2's own CDR writer
from the same schema: a check of the layout, padding included); log times
strictly increase per channel. Prints topic -> count; exits 1 on any failure.

    scripts/check_mcap.py FILE [--expect-topics /a,/b] [--dump]

--dump prints the first message of each topic as JSON.
"""

import argparse
import json
import math
import sys

from mcap.reader import NonSeekingReader, make_reader
from mcap_ros2._dynamic import serialize_dynamic
from mcap_ros2.decoder import DecoderFactory


def to_plain(value):
    """A decoded message as JSON-able data (NaN as the string "NaN")."""
    if isinstance(value, float):
        return "NaN" if math.isnan(value) else value
    if isinstance(value, (bytes, bytearray)):
        return list(value)
    if isinstance(value, (list, tuple)):
        return [to_plain(v) for v in value]
    slots = getattr(value, "__slots__", None)
    if slots is not None:
        return {name: to_plain(getattr(value, name)) for name in slots}
    return value


def check(path, expect_topics, dump):
    """The list of failures (empty: the file passes) and topic -> count."""
    failures = []
    counts = {}
    last_time = {}
    encoders = {}
    first = {}
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True, decoder_factories=[DecoderFactory()])
        header = reader.get_header()
        if header.profile != "ros2":
            failures.append(f"header profile {header.profile!r}, not 'ros2'")
        summary = reader.get_summary()
        if summary is None:
            failures.append("no summary section")
        else:
            for schema in summary.schemas.values():
                if schema.encoding != "ros2msg":
                    failures.append(f"schema {schema.name}: encoding {schema.encoding!r}")
            for channel in summary.channels.values():
                if channel.message_encoding != "cdr":
                    failures.append(
                        f"{channel.topic}: message encoding {channel.message_encoding!r}"
                    )
        try:
            for schema, channel, message, decoded in reader.iter_decoded_messages(
                log_time_order=False
            ):
                topic = channel.topic
                counts[topic] = counts.get(topic, 0) + 1
                prev = last_time.get(topic)
                if prev is not None and message.log_time <= prev:
                    failures.append(
                        f"{topic}: log time {message.log_time} not after {prev} "
                        f"(message {counts[topic]})"
                    )
                last_time[topic] = message.log_time
                if schema.id not in encoders:
                    encoders[schema.id] = serialize_dynamic(
                        schema.name, schema.data.decode()
                    )[schema.name]
                again = encoders[schema.id](decoded)
                if again != message.data:
                    failures.append(
                        f"{topic}: message {counts[topic]} re-encodes to other bytes "
                        f"({len(again)} vs {len(message.data)})"
                    )
                if dump and topic not in first:
                    first[topic] = {
                        "schema": schema.name,
                        "log_time": message.log_time,
                        "sequence": message.sequence,
                        "message": to_plain(decoded),
                    }
        except Exception as e:  # a decoder or reader failure is a failed check
            failures.append(f"reading messages: {type(e).__name__}: {e}")
    linear = {}
    try:
        with open(path, "rb") as f:
            for _, channel, _ in NonSeekingReader(f, validate_crcs=True).iter_messages():
                linear[channel.topic] = linear.get(channel.topic, 0) + 1
    except Exception as e:
        failures.append(f"linear read: {type(e).__name__}: {e}")
    if linear != counts:
        failures.append(f"linear read counts {linear}, indexed read {counts}")
    if expect_topics is not None:
        missing = [t for t in expect_topics if t not in counts]
        extra = [t for t in counts if t not in expect_topics]
        if missing:
            failures.append(f"missing topics: {', '.join(missing)}")
        if extra:
            failures.append(f"unexpected topics: {', '.join(extra)}")
    return failures, counts, first


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("file")
    ap.add_argument("--expect-topics", help="comma-separated topics that must be present (and no others)")
    ap.add_argument("--dump", action="store_true", help="print each topic's first message as JSON")
    args = ap.parse_args()
    expect = None
    if args.expect_topics is not None:
        expect = [t for t in args.expect_topics.split(",") if t]
    try:
        failures, counts, first = check(args.file, expect, args.dump)
    except Exception as e:
        failures, counts, first = [f"{type(e).__name__}: {e}"], {}, {}
    for topic in sorted(counts):
        print(f"{topic} -> {counts[topic]}")
    if args.dump:
        print(json.dumps(first, indent=1))
    for failure in failures:
        print(f"FAIL: {failure}", file=sys.stderr)
    if not counts and not failures:
        print("FAIL: no messages", file=sys.stderr)
        return 1
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
