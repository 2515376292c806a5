"""glimit's classical margins against python-control's on the exported loop.

For every actuator channel i of the loop exported by `glimit robust SPEC --json` (the
controller) and `glimit model SPEC --json` (the plant), builds in python-control the loop
broken at channel i with every other channel closed,

    P = K G (positive feedback, u = K y_s),   l_i = -[feedback(P, S_i, sign=+1)]_ii,
    S_i = I with its i-th diagonal entry zeroed,

and compares with glimit's `margins` (controller.json):
  - every gain crossover (|l| = 1) from 1e-5 to 1e3 Hz, its frequency and phase margin, and the
    delay margin min over them of ((180 + arg l) mod 360) / w, against
    `stability_margins(frd(l_i, omega), returnall=True)`: python-control evaluates l_i's
    state space on its own grid of 400 points per decade from 1e-5 to 1e3 Hz and refines each
    crossover by brentq on the interpolated response. (Its 'poly' method, the roots of the
    24th-order transfer function's polynomials, is ill-conditioned on these loops: on
    specs/glimit-symbolic.toml it misses or misplaces the crossovers below 0.01 Hz by up to
    10 %, where l_i's own response has |l_i| = 1.0000066 at glimit's crossover.);
  - every phase crossover (arg l = 180 deg), its frequency and gain margin, likewise;
  - the disk margin (skew 0) against `disk_margins(l_i, omega)` on the same grid, with glimit's
    refined peak frequency and 1e9 Hz (where l_i has vanished) added: if glimit's peak were not
    the supremum, python's grid would find a larger |S - T| and a smaller alpha.
Frequencies and margins to TOL relative (phase margins relative to max(|PM|, 1 deg)). Prints
every channel's figures; exits 1 beyond the tolerance or on a crossover one side has and the
other has not.

usage: margins_check.py MODEL.json CONTROLLER.json TOL
"""

import json
import sys
import warnings

import control as ct
import numpy as np

LO_HZ, HI_HZ = 1e-5, 1e3
OMEGA = 2 * np.pi * np.logspace(np.log10(LO_HZ), np.log10(HI_HZ), 8 * 400 + 1)


def rel(a, b, floor=0.0):
    return abs(a - b) / max(abs(b), floor, 1e-300)


def loops(model, controller):
    g = ct.ss(*(np.array(model[k]) for k in ("a", "b2", "c_sensor", "d2_sensor")))
    k = ct.ss(*(np.array(controller[k]) for k in ("ac", "bc", "cc", "dc")))
    p = ct.series(g, k)
    n = p.ninputs
    for i in range(n):
        s = np.eye(n)
        s[i, i] = 0.0
        yield i, -ct.feedback(p, s, sign=1)[i, i]


def main():
    model = json.load(open(sys.argv[1]))
    controller = json.load(open(sys.argv[2]))
    tol = float(sys.argv[3])
    failures = []
    worst = {"hz": 0.0, "gm": 0.0, "pm": 0.0, "delay": 0.0, "disk": 0.0}

    def check(what, name, got, want, floor=0.0):
        e = rel(got, want, floor)
        worst[what] = max(worst[what], e)
        if not e <= tol:
            failures.append(f"{name}: {what} glimit {got!r}, python-control {want!r} ({e:.1e})")

    for (i, li), mine in zip(loops(model, controller), controller["margins"]):
        name = mine["channel"]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            gm, pm, _, wpc, wgc, _ = ct.stability_margins(ct.frd(li, OMEGA), returnall=True)
        gm, wpc, pm, wgc = (np.asarray(x) for x in (gm, wpc, pm, wgc))

        theirs_gc = sorted(zip(wgc / (2 * np.pi), pm))
        ours_gc = [(c["hz"], c["phase_margin_deg"], c["delay_margin_s"]) for c in mine["gain_crossovers"]]
        if len(theirs_gc) != len(ours_gc):
            failures.append(f"{name}: gain crossovers at {[c[0] for c in ours_gc]} Hz, python-control {[c[0] for c in theirs_gc]} Hz")
        else:
            for (hz, p, d), (thz, tp) in zip(ours_gc, theirs_gc):
                check("hz", name, hz, thz)
                check("pm", name, p, tp, floor=1.0)
                check("delay", name, d, np.deg2rad(np.remainder(tp, 360.0)) / (2 * np.pi * thz))
        theirs_pc = sorted(zip(wpc / (2 * np.pi), gm))
        ours_pc = [(c["hz"], c["gain_margin"]) for c in mine["phase_crossovers"]]
        if len(theirs_pc) != len(ours_pc):
            failures.append(f"{name}: phase crossovers at {[c[0] for c in ours_pc]} Hz, python-control {[c[0] for c in theirs_pc]} Hz")
        else:
            for (hz, g), (thz, tg) in zip(ours_pc, theirs_pc):
                check("hz", name, hz, thz)
                check("gm", name, g, tg)
        if theirs_gc:
            their_delay = min(np.deg2rad(np.remainder(p, 360.0)) / (2 * np.pi * hz) for hz, p in theirs_gc)
            if mine["delay_margin"] is None:
                failures.append(f"{name}: no delay margin, python-control {their_delay}")
            else:
                check("delay", name, mine["delay_margin"]["s"], their_delay)

        disk = mine["disk_margin"]
        extra = [1e9] + ([disk["hz"]] if disk["hz"] is not None else [])
        omega = np.sort(np.concatenate([OMEGA, 2 * np.pi * np.array(extra)]))
        their_disk = float(ct.disk_margins(li, omega, skew=0.0)[0])
        check("disk", name, disk["alpha"], their_disk)

        pmx = mine["phase_margin"]
        print(
            f"  {name:<5} gain crossovers {len(ours_gc)} (python-control {len(theirs_gc)}), "
            f"phase crossovers {len(ours_pc)} ({len(theirs_pc)}); "
            f"phase margin {pmx['deg'] if pmx else None!s:.12} deg; "
            f"delay margin {mine['delay_margin']['s'] if mine['delay_margin'] else None!s:.12} s; "
            f"disk margin {disk['alpha']:.10f} (python-control {their_disk:.10f})"
        )
    print(
        "  worst relative differences: "
        + ", ".join(f"{k} {v:.1e}" for k, v in worst.items())
        + f" (tolerance {tol:g})"
    )
    if failures:
        for f in failures:
            print(f"margins_check: {f}")
        sys.exit(1)


if __name__ == "__main__":
    main()
