#!/usr/bin/env python3
"""The Monte-Carlo summary of a sweep's per-seed rows, computed with numpy, for the test that
holds wishbone's summary to it: per (other axes, case, model, metric) the number of seeds,
mean, sample standard deviation (ddof = 1) and the 5th and 95th percentiles (numpy's default
linear method). Reads the sweep CSV (`wishbone sweep … --csv rows.csv`), writes JSON lines.

    python3 tests/reference/montecarlo_stats.py rows.csv seed > stats.jsonl
"""
import csv
import json
import sys

import numpy as np


def main():
    path, seed_col = sys.argv[1], sys.argv[2]
    with open(path) as f:
        r = csv.reader(f)
        head = next(r)
        rows = list(r)
    ci, mi = head.index("case"), head.index("model")
    axes = head[1:ci]
    others = [i + 1 for i, a in enumerate(axes) if a != seed_col]
    metrics = head[mi + 1:]
    groups = {}
    order = []
    for row in rows:
        key = tuple(row[i] for i in others) + (row[ci], row[mi])
        if key not in groups:
            groups[key] = []
            order.append(key)
        groups[key].append(row)
    for key in order:
        for m, name in enumerate(metrics):
            x = np.array([float(row[mi + 1 + m]) for row in groups[key] if row[mi + 1 + m] != ""])
            if x.size == 0:
                continue
            print(json.dumps({
                "values": [float(v) for v in key[:-2]], "case": key[-2], "model": key[-1],
                "metric": name, "n": int(x.size), "mean": float(np.mean(x)),
                "std": float(np.std(x, ddof=1)) if x.size > 1 else 0.0,
                "p5": float(np.percentile(x, 5)), "p95": float(np.percentile(x, 95)),
            }))


if __name__ == "__main__":
    main()
