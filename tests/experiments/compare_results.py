#!/usr/bin/env python3
"""Compares two experiment results.json files number for number.

    compare_results.py A/results.json B/results.json

Exit 0 when every value is identical (numbers compared exactly, as parsed by Python's
json: the shortest round-trip decimal of a double reads back to the same double), except
the fields that describe the run rather than its results: config.date_utc,
config.git_revision, config.threads, config.mpi_ranks, config.resume, config.trials.
Exit 1 listing the first differences otherwise.
"""

import json
import math
import sys

IGNORED = {("config", "date_utc"), ("config", "git_revision"), ("config", "threads"),
           ("config", "mpi_ranks"), ("config", "resume"), ("config", "trials")}


def differences(a, b, path=()):
    if path[:2] in IGNORED:
        return
    if isinstance(a, dict) and isinstance(b, dict):
        for key in sorted(set(a) | set(b)):
            if (path + (key,))[:2] in IGNORED:
                continue
            if key not in a or key not in b:
                yield "/".join(path + (key,)), a.get(key, "<missing>"), b.get(key, "<missing>")
                continue
            yield from differences(a[key], b[key], path + (key,))
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            yield "/".join(path), f"{len(a)} items", f"{len(b)} items"
            return
        for i, (x, y) in enumerate(zip(a, b)):
            yield from differences(x, y, path + (str(i),))
    elif isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return
    elif type(a) is not type(b) or a != b:
        yield "/".join(path), a, b


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    with open(sys.argv[1]) as f:
        a = json.load(f)
    with open(sys.argv[2]) as f:
        b = json.load(f)
    found = list(differences(a, b))
    for where, x, y in found[:20]:
        print(f"{where}: {x!r} != {y!r}")
    if found:
        print(f"{len(found)} differences between {sys.argv[1]} and {sys.argv[2]}")
        return 1
    print(f"identical results: {sys.argv[1]} and {sys.argv[2]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
