#!/usr/bin/env python3
"""Checks that merged sweep outputs equal a single-process sweep record by record.

    python3 tests/same_sweep.py POINTS SINGLE.jsonl OTHER.jsonl...

Every line is compared as JSON after dropping what may differ between two runs of the same
sweep: each record's "seconds" (wall time) and the header's "shard". Exit 1 with the first
difference.
"""
import json
import sys


def records(path):
    with open(path) as f:
        lines = [json.loads(line) for line in f]
    for r in lines[1:]:
        r.pop("seconds", None)
    if lines:
        lines[0].pop("shard", None)
    return lines


def main():
    points = int(sys.argv[1])
    single = records(sys.argv[2])
    if len(single) != points + 1:
        sys.exit(f"{sys.argv[2]}: {len(single) - 1} records, expected {points}")
    for other in sys.argv[3:]:
        b = records(other)
        if len(b) != len(single):
            sys.exit(f"{other}: {len(b) - 1} records, expected {points}")
        for i, (x, y) in enumerate(zip(single, b)):
            if x != y:
                sys.exit(f"{other}: line {i + 1} differs:\n  single {x}\n  other  {y}")
    print(f"{points} records equal in {len(sys.argv) - 3} merged sweep(s)")


if __name__ == "__main__":
    main()
