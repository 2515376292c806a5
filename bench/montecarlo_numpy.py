#!/usr/bin/env python3
"""The Monte Carlo's frequency-domain work in plain numpy, on glimit's exported closed loops.

`cargo run --release --example montecarlo -- --export DIR` writes, for every draw, the closed
loop glimit's sweep builds (A 24x24, B 24x3, the sites' C 3Sx24 and D 3Sx3) and glimit's own
result (stable count, envelope). This script starts from those matrices, so it does NOT
re-evaluate the model nor close the loop (glimit's timing includes both), and for every
draw:

  - numpy.linalg.eigvals(A) (batched over the draws): stable when every real part is < 0;
  - if stable, at the 201 frequencies: X = solve(j w I - A, B) (batched over frequencies),
    G = C X + D, the largest singular value of each 3x3 site block
    (numpy.linalg.svd(..., compute_uv=False), batched), the max over the sites;
  - the envelope: the max over the stable draws, per frequency.

It prints the time (the arrays are loaded before the clock starts), the fraction stable, the
envelope's maximum and its largest relative difference from glimit's, and asserts agreement
to 1e-9 relative (and the same stable draws).

With --exact K it then recomputes, at the K frequencies where the two envelopes differ most,
and at the envelope's peak, the envelope's draw in 40-digit arithmetic (mpmath), to say
which side is closer.

Usage: montecarlo_numpy.py DIR [--chunk K] [--exact K]   (K draws per batched solve, default 25)
Not run in CI; needs numpy (threadpoolctl optional, for the BLAS report; mpmath for --exact).
"""

import argparse
import json
import os
import sys
import time

import numpy as np


def blas_report():
    try:
        from threadpoolctl import threadpool_info
    except ImportError:
        np.show_config()
        return
    for p in threadpool_info():
        print(
            "blas: {} {} ({}), {} threads, {}".format(
                p.get("internal_api"),
                p.get("version"),
                p.get("architecture"),
                p.get("num_threads"),
                os.path.basename(p.get("filepath", "")),
            )
        )


def load(directory, meta, name):
    shape = meta["shapes"][name]
    a = np.fromfile(os.path.join(directory, name + ".bin"), dtype="<f8")
    return a.reshape(shape)


def envelope(A, B, C, D, grid, chunk):
    """Stable mask, and the max over stable draws of the worst site's largest singular
    value of the transmissibility at each frequency of grid."""
    draws, n, _ = A.shape
    sites = C.shape[1] // 3
    eig = np.linalg.eigvals(A)  # (draws, n), batched
    stable = eig.real.max(axis=1) < 0.0
    env = np.zeros(len(grid))
    jw = 1j * (2.0 * np.pi * np.asarray(grid))  # (F,)
    eye = np.eye(n)
    idx = np.flatnonzero(stable)
    for start in range(0, len(idx), chunk):
        k = idx[start : start + chunk]
        # (k, F, n, n): j w I - A, one matrix per draw and frequency.
        m = jw[None, :, None, None] * eye - A[k][:, None, :, :]
        b = np.broadcast_to(B[k][:, None, :, :], m.shape[:2] + B.shape[1:])
        x = np.linalg.solve(m, b)  # (k, F, n, 3)
        g = C[k][:, None] @ x + D[k][:, None]  # (k, F, 3S, 3)
        g = g.reshape(g.shape[:2] + (sites, 3, 3))
        sv = np.linalg.svd(g, compute_uv=False)[..., 0]  # (k, F, S), largest first
        env = np.maximum(env, sv.max(axis=2).max(axis=0))
    return stable, env


def worst_site_sv(A, B, C, D, f):
    """The worst site's largest singular value of one closed loop at f Hz (float64)."""
    n = A.shape[0]
    g = C @ np.linalg.solve(1j * (2.0 * np.pi * f) * np.eye(n) - A, B) + D
    return max(np.linalg.svd(g[3 * s : 3 * s + 3], compute_uv=False)[0] for s in range(len(g) // 3))


def exact_worst_site_sv(A, B, C, D, f, digits=40):
    """The same in `digits`-digit arithmetic (mpmath), from the same float64 matrices and the
    same float64 angular frequency 2 pi f."""
    import mpmath as mp

    mp.mp.dps = digits
    n = A.shape[0]
    w = mp.mpf(float(2.0 * np.pi * f))
    m = mp.matrix(n, n)
    for r in range(n):
        for c in range(n):
            m[r, c] = (mp.mpc(0, w) if r == c else 0) - mp.mpf(A[r, c])
    x = mp.matrix(n, B.shape[1])
    for k in range(B.shape[1]):
        xk = mp.lu_solve(m, mp.matrix(B[:, k].tolist()))
        for r in range(n):
            x[r, k] = xk[r]
    g = mp.matrix(C.tolist()) * x + mp.matrix(D.tolist())
    best = mp.mpf(0)
    for s in range(C.shape[0] // 3):
        blk = g[3 * s : 3 * s + 3, 0:3]
        best = max(best, max(mp.re(e) for e in mp.eighe(blk.H * blk, eigvals_only=True)))
    return float(mp.sqrt(best))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("dir")
    ap.add_argument("--chunk", type=int, default=25)
    ap.add_argument("--tolerance", type=float, default=1e-9)
    ap.add_argument("--quiet", action="store_true", help="no BLAS report")
    ap.add_argument("--exact", type=int, default=0, metavar="K")
    a = ap.parse_args()

    with open(os.path.join(a.dir, "meta.json")) as f:
        meta = json.load(f)
    A, B, C, D = (load(a.dir, meta, k) for k in "ABCD")
    abscissa = load(a.dir, meta, "abscissa")
    grid = np.array(meta["grid_hz"])
    draws = meta["draws"]
    if not a.quiet:
        print("numpy {}, python {}".format(np.__version__, sys.version.split()[0]))
        blas_report()

    start = time.perf_counter()
    stable, env = envelope(A, B, C, D, grid, a.chunk)
    elapsed = time.perf_counter() - start

    ref = np.array(meta["glimit"]["envelope"])
    assert ref.shape == env.shape, (ref.shape, env.shape)
    rel = np.abs(env - ref) / np.abs(ref)
    worst = float(rel.max())
    same_stable = bool(np.array_equal(stable, abscissa < 0.0))
    print(
        "numpy time_s={:.6f} draws_per_s={:.1f} stable={}/{} ({:.4f}) "
        "envelope_max={:.17e} glimit_envelope_max={:.17e} max_rel_diff={:.3e} "
        "at_hz={:.6g} same_stable_draws={}".format(
            elapsed,
            draws / elapsed,
            int(stable.sum()),
            draws,
            stable.mean(),
            env.max(),
            ref.max(),
            worst,
            grid[int(rel.argmax())],
            same_stable,
        )
    )
    picks = list(np.argsort(-rel)[: a.exact])
    if a.exact and int(env.argmax()) not in picks:
        picks.append(int(env.argmax()))  # and the envelope's peak
    if picks:
        try:
            import mpmath  # noqa: F401
        except ImportError:
            print("--exact: mpmath is not installed, skipped")
            picks = []
    for fi in picks:
        f = grid[fi]
        vals = [worst_site_sv(A[i], B[i], C[i], D[i], f) for i in np.flatnonzero(stable)]
        i = np.flatnonzero(stable)[int(np.argmax(vals))]
        ex = exact_worst_site_sv(A[i], B[i], C[i], D[i], f)
        print(
            "exact f={:.6g} Hz draw {}: {:.17e}; numpy {:.3e}, glimit {:.3e} relative".format(
                f, i, ex, abs(env[fi] - ex) / ex, abs(ref[fi] - ex) / ex
            )
        )
    assert same_stable, "numpy and glimit disagree on which draws are stable"
    assert int(stable.sum()) == meta["glimit"]["stable"]
    assert worst <= a.tolerance, "envelope differs from glimit's by {:.3e}".format(worst)


if __name__ == "__main__":
    main()
