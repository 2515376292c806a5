"""W1 with CasADi SX: the 14-symbol g-LIMIT plant (A, B1, B2, C, D1, D2 of eq. 76) built
from the TM as a user of CasADi would write it, with the closed-form M_X^-1 of eq. (83).
Geometry and numbers are those of specs/glimit-symbolic.toml (read with tomllib). Writes
w1.c (CasADi's C code generator) and prints the SX operation count.

Usage: w1.py SPEC [--float]. With --float the C is generated for `casadi_real` = float (and
`casadi_int` = int), for the Cortex-M4F peer (bench/casadi/m4f.sh); without it, double.
"""
import math
import sys
import tomllib

import casadi as ca

spec_path = sys.argv[1]
single = "--float" in sys.argv[2:]
with open(spec_path, "rb") as f:
    spec = tomllib.load(f)

names = ["mass", "ixx", "iyy", "izz", "ixy", "ixz", "iyz", "cm_x", "cm_y", "cm_z",
         "k_scale_1", "k_scale_2", "c_scale_1", "c_scale_2"]
p = ca.SX.sym("p", 14)
sym = {n: p[i] for i, n in enumerate(names)}


def val(x):
    return sym[x] if isinstance(x, str) else x


def vec(v):
    return ca.vertcat(*[val(x) for x in v])


def skew(r):
    return ca.vertcat(ca.horzcat(0, -r[2], r[1]), ca.horzcat(r[2], 0, -r[0]), ca.horzcat(-r[1], r[0], 0))


def tensor(t):
    if isinstance(t, (int, float)):
        return ca.SX.eye(3) * t
    if not isinstance(t[0], list):
        return ca.diag(ca.vertcat(*t))
    return ca.vertcat(*[ca.horzcat(*row) for row in t])


plat = spec["platform"]
M = val(plat["mass"])
rc = vec(plat["cm"])
i = plat["inertia"]
Im = ca.vertcat(
    ca.horzcat(val(i["xx"]), -val(i["xy"]), -val(i["xz"])),
    ca.horzcat(-val(i["xy"]), val(i["yy"]), -val(i["yz"])),
    ca.horzcat(-val(i["xz"]), -val(i["yz"]), val(i["zz"])),
)
I3 = ca.SX.eye(3)
Z3 = ca.SX.zeros(3, 3)
Iinv = ca.inv(Im)  # 3x3 symbolic inverse (adjugate / determinant)
# eq. (83)
Minv = ca.vertcat(ca.horzcat(I3 / M, skew(rc) @ Iinv), ca.horzcat(Z3, Iinv))

KX = ca.SX.zeros(6, 6)
CX = ca.SX.zeros(6, 6)
for u in spec["umbilical"]:
    ru = vec(u["attach"])
    P = ca.horzcat(I3, -skew(ru))
    K = tensor(u["stiffness"]) * val(u.get("stiffness_scale", 1.0))
    C = tensor(u["damping"]) * val(u.get("damping_scale", 1.0))
    arm = skew(ru - rc)
    KX += ca.vertcat(K @ P, arm @ K @ P)
    CX += ca.vertcat(C @ P, arm @ C @ P)

A = ca.vertcat(ca.horzcat(ca.SX.zeros(6, 6), ca.SX.eye(6)), ca.horzcat(-Minv @ KX, -Minv @ CX))
rd = vec(spec["disturbance"]["point"])
lower_b1 = ca.horzcat(-Minv @ ca.vertcat(M * I3, Z3), Minv @ ca.vertcat(I3, skew(rd - rc)))
B1 = ca.vertcat(ca.SX.zeros(6, 6), lower_b1)
St = ca.SX([[1, 0], [0, 0], [0, 1]])
cols = []
rows_p = []
for m in spec["module"]:
    az = math.radians(m["azimuth_deg"]) if "azimuth_deg" in m else m["azimuth"]
    c, s = math.cos(az), math.sin(az)
    Cm = ca.SX([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    cs = Cm @ St
    rf = vec(m["actuator"])
    cols.append(Minv @ ca.vertcat(cs, skew(rf - rc) @ cs))
    rp = vec(m["position_sensor"])
    rows_p.append(St.T @ Cm.T @ ca.horzcat(I3, -skew(rp)))
lower_b2 = ca.horzcat(*cols)
n = len(spec["module"])
B2 = ca.vertcat(ca.SX.zeros(6, 2 * n), lower_b2)
Cp = ca.vertcat(ca.horzcat(ca.vertcat(*rows_p), ca.SX.zeros(2 * n, 6)), A[6:, :])
D1 = ca.vertcat(ca.SX.zeros(2 * n, 6), lower_b1)
D2 = ca.vertcat(ca.SX.zeros(2 * n, 2 * n), lower_b2)

outs = [ca.densify(x) for x in (A, B1, B2, Cp, D1, D2)]
f = ca.Function("w1", [p], outs, ["p"], ["a", "b1", "b2", "c", "d1", "d2"])
print(f"CasADi SX operations (n_instructions - inputs/outputs): {f.n_instructions()} instructions, "
      f"{f.n_nodes()} nodes")
if single:
    f.generate("w1.c", {"casadi_real": "float", "casadi_int": "int"})
else:
    f.generate("w1.c")
