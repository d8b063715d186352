#!/usr/bin/env python3
"""Reads an MCAP file with the `mcap` package from PyPI (an independent reader of what
stinger-record writes) and prints one JSON object: the file's channels (topic, message
encoding, metadata, schema name and encoding, whether the schema is valid JSON, the message
count by iteration and by the summary's statistics) and, per topic, the messages' log times
and JSON data (`--data`; topics matching `--skip` keep only counts)."""

import argparse
import json
import sys

from mcap.reader import make_reader


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("file")
    ap.add_argument("--data", action="store_true", help="print every message's data")
    ap.add_argument("--skip", default="/scene,/tf,/log", help="comma-separated topic suffixes without data")
    args = ap.parse_args()
    skip = tuple(s for s in args.skip.split(",") if s)
    with open(args.file, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        stats = summary.statistics.channel_message_counts if summary and summary.statistics else {}
        channels = {}
        for cid, ch in (summary.channels if summary else {}).items():
            schema = summary.schemas.get(ch.schema_id) if ch.schema_id else None
            valid = None
            if schema is not None:
                try:
                    json.loads(schema.data)
                    valid = True
                except ValueError:
                    valid = False
            channels[ch.topic] = {
                "message_encoding": ch.message_encoding,
                "metadata": dict(ch.metadata),
                "schema_name": schema.name if schema else "",
                "schema_encoding": schema.encoding if schema else "",
                "schema_valid_json": valid,
                "statistics_count": stats.get(cid, 0),
                "count": 0,
                "log_time_ns": [],
                "data": [],
            }
        f.seek(0)
        reader = make_reader(f)
        for schema, channel, message in reader.iter_messages():
            c = channels[channel.topic]
            c["count"] += 1
            value = json.loads(message.data)
            if args.data and not channel.topic.endswith(skip):
                c["log_time_ns"].append(message.log_time)
                c["data"].append(value)
    json.dump({"channels": channels}, sys.stdout)
    return 0


if __name__ == "__main__":
    sys.exit(main())
