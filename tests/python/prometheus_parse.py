"""Parses Prometheus' text format with prometheus_client's own parser (a third-party reader, not
ours) from stdin and prints one JSON object: per family its type and samples.

{"family": {"type": "counter", "samples": [[name, {labels}, value], ...]}, ...}
"""
import json
import sys

from prometheus_client.parser import text_string_to_metric_families


def main():
    out = {}
    for family in text_string_to_metric_families(sys.stdin.read()):
        out[family.name] = {
            "type": family.type,
            "samples": [[s.name, s.labels, s.value] for s in family.samples],
        }
    json.dump(out, sys.stdout)


if __name__ == "__main__":
    main()
