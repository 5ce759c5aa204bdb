#!/usr/bin/env python3
"""Validate a teleassist MCAP recording with the official Python `mcap` reader.

    python3 -m venv .venv-mcap && .venv-mcap/bin/pip install -r scripts/requirements-mcap.txt
    teleassist trial --scenario scenarios/door-feasibility.toml --start right \
        --operator operators/expert.toml --method dc-aa --duration 8 --record out/mcap
    .venv-mcap/bin/python scripts/validate_mcap.py out/mcap/expert-001-right-dc-aa.mcap

The expectations come from the `.summary.json` that `--record` writes beside the file (what
the Rust writer says it wrote): the topics, their schema names and encodings, the message count
of each, and the log-time range. The script reads the file twice, independently of the Rust
reader: once through its summary section (channels, schemas, statistics) with CRC checks, and
once by iterating every message in file order, decoding each: the Foxglove types with
Foxglove's published protobuf schemas (`foxglove-schemas-protobuf`), our own topics as JSON.
Any mismatch is printed and the exit status is 1.
"""

import argparse
import json
import sys
from collections import Counter
from pathlib import Path

from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
from google.protobuf.descriptor_pb2 import FileDescriptorSet
from mcap.reader import make_reader

# Foxglove's published message classes, by schema name.
FOXGLOVE_TYPES = {
    "foxglove.FrameTransforms": FrameTransforms,
    "foxglove.SceneUpdate": SceneUpdate,
}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("file", type=Path, help="the .mcap file")
    parser.add_argument(
        "--expected",
        type=Path,
        help="the writer's summary (default: FILE with .summary.json for .mcap)",
    )
    args = parser.parse_args()
    expected_path = args.expected or args.file.with_suffix(".summary.json")
    expected = json.loads(expected_path.read_text())
    problems = []

    def check(what, got, want):
        if got != want:
            problems.append(f"{what}: got {got!r}, expected {want!r}")

    want_topics = {t["topic"]: t for t in expected["topics"]}
    with args.file.open("rb") as f:
        reader = make_reader(f, validate_crcs=True)
        summary = reader.get_summary()
        if summary is None:
            problems.append("no summary section")
        else:
            topics = {c.topic: c for c in summary.channels.values()}
            check("topics in the summary", sorted(topics), sorted(want_topics))
            for topic, channel in topics.items():
                want = want_topics.get(topic)
                if want is None:
                    continue
                schema = summary.schemas.get(channel.schema_id)
                check(f"{topic} schema", schema and schema.name, want["schema"])
                check(f"{topic} schema encoding", schema and schema.encoding, want["schema_encoding"])
                check(f"{topic} message encoding", channel.message_encoding, want["message_encoding"])
                if schema is not None and schema.encoding == "jsonschema":
                    json.loads(schema.data)  # the schema text is JSON
                elif schema is not None and schema.encoding == "protobuf":
                    descriptors = FileDescriptorSet.FromString(schema.data)
                    names = {
                        f"{f.package}.{m.name}" for f in descriptors.file for m in f.message_type
                    }
                    check(f"{topic} schema defines its type", schema.name in names, True)
            stats = summary.statistics
            check("statistics message count", stats and stats.message_count, expected["messages"])
            if stats is not None:
                for topic, channel in topics.items():
                    want = want_topics.get(topic)
                    if want is not None:
                        check(
                            f"{topic} statistics count",
                            stats.channel_message_counts.get(channel.id, 0),
                            want["messages"],
                        )

        counts = Counter()
        times = []
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            counts[channel.topic] += 1
            times.append(message.log_time)
            if channel.message_encoding == "protobuf":
                decoder = FOXGLOVE_TYPES.get(schema.name if schema else "")
                if decoder is None:
                    problems.append(f"{channel.topic}: no published type for {schema and schema.name}")
                    continue
                decoded = decoder.FromString(message.data)
                if decoded.SerializeToString() != message.data:
                    problems.append(f"{channel.topic} message {message.sequence}: fields unknown to Foxglove's schema")
                if channel.topic == "/tf":
                    stamp = decoded.transforms[0].timestamp
                    check(f"/tf message {message.sequence} time", stamp.seconds * 10**9 + stamp.nanos, message.log_time)
            else:
                try:
                    json.loads(message.data)
                except ValueError as e:
                    problems.append(f"{channel.topic} message {message.sequence}: not JSON ({e})")
            want = want_topics.get(channel.topic)
            if want is not None and (schema is None or schema.name != want["schema"]):
                problems.append(f"{channel.topic} message {message.sequence}: wrong schema")
    check(
        "message counts",
        dict(sorted(counts.items())),
        {t: w["messages"] for t, w in sorted(want_topics.items()) if w["messages"] > 0},
    )
    check("first log time (ns)", min(times, default=None), expected["start_ns"])
    check("last log time (ns)", max(times, default=None), expected["end_ns"])
    check("file size", args.file.stat().st_size, expected["bytes"])

    if problems:
        for p in problems:
            print(f"{args.file}: {p}", file=sys.stderr)
        return 1
    total = sum(counts.values())
    print(
        f"{args.file}: ok ({len(counts)} topics, {total} messages, official mcap reader, "
        "Foxglove types decoded with foxglove-schemas-protobuf)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
