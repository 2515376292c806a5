#!/usr/bin/env python3
"""Reads criterion's estimates (target/criterion/*/*/new/estimates.json) from the last
`cargo bench --bench evaluate` and prints the table of BENCHMARKS.md: the time (criterion's slope estimate) of each
evaluator and its ratio to the reference evaluator of the same workload, same run."""
import json
import pathlib

import os

# CARGO_TARGET_DIR as cargo bench used it (for example target/native for a native build).
root = pathlib.Path(os.environ.get("CARGO_TARGET_DIR") or pathlib.Path(__file__).resolve().parent.parent / "target") / "criterion"
for group in ["W1 symbolic", "W2 numeric"]:
    gdir = root / group
    if not gdir.exists():
        continue
    rows = []
    for bench in sorted(gdir.iterdir()):
        est = bench / "new" / "estimates.json"
        if est.exists():
            e = json.loads(est.read_text())
            # criterion reports the slope of its linear sampling when it has one, as here.
            mean = (e.get("slope") or e["mean"])["point_estimate"]
            name = json.loads((bench / "new" / "benchmark.json").read_text())["function_id"]
            rows.append((name, mean))
    ref = dict(rows).get("reference (fixed-size nalgebra)")
    print(f"\n{group}\n\n| evaluator | ns / evaluation | reference / this |\n|---|---:|---:|")
    for name, mean in rows:
        ratio = f"{ref / mean:.1f}x" if ref else ""
        print(f"| {name} | {mean:.1f} | {ratio} |")
