#!/usr/bin/env python3
"""Check glimit's structured-singular-value bounds against SLICOT AB13MD.

Usage: ab13md.py POINTS.json

POINTS.json is {"blocks": [3, 3, 2, ...], "points": [{"hz": 0.1, "re": [[...], ...],
"im": [[...], ...], "upper": 0.83, "lower": 0.80}, ...]}: the block sizes of the full complex
uncertainty, and at each point the real and imaginary parts of M (rows, n x n) with glimit's
upper and lower bounds on mu(M).

AB13MD (through slycot, all blocks complex, itype 2) computes the D-scaling upper bound of
Fan, Tits & Doyle (1991), which for complex blocks is inf_D sigma_max(D M D^-1), the quantity
glimit's upper bound minimises. Every point must satisfy

    |upper - ab13md| / ab13md <= 0.01     and     lower <= ab13md * (1 + 1e-6),

and there must be at least 20 points. Prints one line per point,
`hz  glimit_upper  ab13md  rel_diff  glimit_lower`, then a summary line; exits non-zero
with the failures listed otherwise.

Needs numpy and slycot (0.7.1 has manylinux wheels):
    python3 -m venv /tmp/venv && /tmp/venv/bin/pip install numpy slycot
"""

import json
import sys

import numpy as np
import slycot

RELATIVE_TOLERANCE = 0.01
LOWER_SLACK = 1e-6
MIN_POINTS = 20


def fail(message):
    print(f"ab13md: FAILED: {message}", file=sys.stderr)
    sys.exit(1)


def load(path):
    with open(path, encoding="utf-8") as f:
        data = json.load(f)
    blocks = [int(b) for b in data["blocks"]]
    if not blocks or any(b <= 0 for b in blocks):
        fail(f"{path}: the blocks {blocks} are not positive sizes")
    return blocks, data["points"]


def matrix(point, n):
    z = np.array(point["re"], dtype=float) + 1j * np.array(point["im"], dtype=float)
    if z.shape != (n, n):
        fail(f"point at {point['hz']} Hz: M is {z.shape}, the blocks sum to {n}")
    if not np.all(np.isfinite(z)):
        fail(f"point at {point['hz']} Hz: M has non-finite entries")
    return z


def main(argv):
    if len(argv) != 2:
        fail("usage: ab13md.py POINTS.json")
    blocks, points = load(argv[1])
    n = sum(blocks)
    nblock = np.array(blocks, dtype=np.int64)
    itype = np.full(len(blocks), 2, dtype=np.int64)

    failures = []
    worst = 0.0
    print(f"# {'hz':>10} {'glimit_upper':>14} {'ab13md':>14} {'rel_diff':>10} {'glimit_lower':>14}")
    for point in points:
        hz = float(point["hz"])
        z = matrix(point, n)
        upper = float(point["upper"])
        lower = float(point["lower"])
        reference, _d, _g, _x = slycot.ab13md(z, nblock, itype)
        reference = float(reference)
        if reference > 0.0:
            rel = abs(upper - reference) / reference
        else:
            rel = 0.0 if upper == 0.0 else float("inf")
        worst = max(worst, rel)
        print(f"{hz:12.6g} {upper:14.8g} {reference:14.8g} {rel:10.2e} {lower:14.8g}")
        if not rel <= RELATIVE_TOLERANCE:
            failures.append(
                f"{hz} Hz: glimit upper {upper} vs AB13MD {reference} (relative {rel:.3e})"
            )
        if not lower <= reference * (1.0 + LOWER_SLACK):
            failures.append(f"{hz} Hz: glimit lower {lower} above AB13MD's upper {reference}")

    if len(points) < MIN_POINTS:
        failures.append(f"only {len(points)} points, at least {MIN_POINTS} needed")
    if failures:
        fail("\n  " + "\n  ".join(failures))
    print(f"ab13md: {len(points)} points, worst relative difference {worst:.3e}")


if __name__ == "__main__":
    main(sys.argv)
