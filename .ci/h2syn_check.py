"""glimit's H2 synthesis of the model-based reference against python-control's h2syn.

Reads the JSON of `glimit design SPEC --reference --plant FILE` (the generalized plant, the
library's full-order controller, its closed-loop H2 norm and poles), synthesizes the H2
controller with python-control's `h2syn` (SLICOT SB10HD), closes the loop, and compares.

SB10HD is given the plant as glimit's solver takes it (`scaled`: the states scaled by powers
of two, the controls and measurements normalized so that D12' D12 = I and D21 D21' = I). That
is the same plant up to an exact change of coordinates, with the same optimal closed loop,
norm and poles. On the raw plant (entries from 3e-5 to 6e5 on the reference spec) SB10HD's
controller is 0.1 % above the optimum: it is run there too and printed, and glimit's
controller must be no worse than it. On the scaled plant the two are compared:

- the closed loop's H2 norm (from its Lyapunov equation, scipy) with glimit's closed-loop
  norm and with glimit's Riccati norm, each to TOL relative;
- the closed-loop poles, matched one to one (nearest first), each to TOL relative to the
  spectral radius (the H2 controller is unique, so the closed loops' poles are too, whatever
  the realization: the separation principle puts them at eig(A + B2 F) and eig(A + L C2)).

Exits non-zero beyond TOL.
"""

import json
import sys

import control
import numpy as np
import scipy.linalg


def closed_loop(p, ak, bk, ck):
    a, b1, b2 = p["a"], p["b1"], p["b2"]
    c1, c2, d12, d21, d22 = p["c1"], p["c2"], p["d12"], p["d21"], p["d22"]
    n, nk = a.shape[0], ak.shape[0]
    acl = np.block([[a, b2 @ ck], [bk @ c2, ak + bk @ d22 @ ck]])
    bcl = np.vstack([b1, bk @ d21])
    ccl = np.hstack([c1, d12 @ ck])
    return acl, bcl, ccl


def h2_norm(acl, bcl, ccl):
    if np.max(np.linalg.eigvals(acl).real) >= 0:
        return np.inf
    gram = scipy.linalg.solve_continuous_lyapunov(acl, -bcl @ bcl.T)
    return float(np.sqrt(np.trace(ccl @ gram @ ccl.T)))


def matrices(blocks):
    return {k: np.array(blocks[k], dtype=float).reshape(len(blocks[k]), -1) for k in
            ["a", "b1", "b2", "c1", "c2", "d11", "d12", "d21", "d22"]}


def synthesized(p):
    """python-control's H2 controller of plant p, and its closed loop (A, B, C)."""
    nu, ny = p["b2"].shape[1], p["c2"].shape[0]
    plant = control.ss(
        p["a"],
        np.hstack([p["b1"], p["b2"]]),
        np.vstack([p["c1"], p["c2"]]),
        np.block([[p["d11"], p["d12"]], [p["d21"], p["d22"]]]),
    )
    k = control.h2syn(plant, ny, nu)
    if np.any(np.atleast_2d(k.D) != 0):
        raise SystemExit("h2syn returned a controller with feedthrough")
    return closed_loop(p, np.atleast_2d(k.A), np.atleast_2d(k.B), np.atleast_2d(k.C))


def main(path, tol):
    data = json.load(open(path))
    failures = 0
    ours_cl = data["h2_norm_closed_loop"]
    try:
        raw = h2_norm(*synthesized(matrices(data)))
        status = "ok" if ours_cl <= raw * (1 + tol) else "FAIL"
        failures += status == "FAIL"
        print(f"  H2 norm, SB10HD on the raw plant: {raw:.12e} ({(raw - ours_cl) / ours_cl:+.2e} relative to glimit's; glimit no worse: {status})")
    except Exception as e:  # slycot's arithmetic errors: reported, not fatal
        print(f"  H2 norm, SB10HD on the raw plant: fails ({type(e).__name__}: {str(e).strip()})")
    acl, bcl, ccl = synthesized(matrices(data["scaled"]))
    theirs = h2_norm(acl, bcl, ccl)
    ours_ric = data["h2_norm_riccati"]
    for label, ours in [("closed loop", ours_cl), ("Riccati", ours_ric)]:
        rel = abs(ours - theirs) / theirs
        status = "ok" if rel <= tol else "FAIL"
        failures += status == "FAIL"
        print(f"  H2 norm ({label}): glimit {ours:.12e}, SB10HD on the scaled plant {theirs:.12e}, relative {rel:.2e} {status}")
    ours_poles = [complex(re, im) for re, im in data["closed_loop_poles"]]
    their_poles = list(np.linalg.eigvals(acl))
    radius = max(abs(z) for z in their_poles)
    if len(ours_poles) != len(their_poles):
        print(f"  poles: {len(ours_poles)} in glimit, {len(their_poles)} in python-control FAIL")
        return 1
    # Nearest-first one-to-one matching.
    remaining = list(their_poles)
    worst = 0.0
    for z in sorted(ours_poles, key=lambda z: (z.real, z.imag)):
        j = min(range(len(remaining)), key=lambda i: abs(remaining[i] - z))
        worst = max(worst, abs(remaining[j] - z) / radius)
        remaining.pop(j)
    status = "ok" if worst <= tol else "FAIL"
    failures += status == "FAIL"
    print(f"  poles: {len(ours_poles)}, largest difference {worst:.2e} of the spectral radius {radius:.3e} {status}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], float(sys.argv[2])))
