#!/usr/bin/env python3
"""An implementation of Pacejka's Magic Formula 6.1 written apart from wishbone's
(src/plant/tire/magic_formula.rs), from the published equations: Pacejka, Tire and Vehicle
Dynamics, 3rd ed. (2012), section 4.3.2, equations (4.E1)-(4.E78), no turn slip (every zeta
is 1). It reads the .tir file with its own parser, evaluates the formula over a grid of loads,
slips, inclinations and speeds with numpy (vectorised), and writes the committed fixture
tests/reference/fixtures/mf61_205_60R15.csv that tests/tire.rs holds wishbone's formula to.

    python3 tests/reference/magic_formula.py

Choices where the published texts differ (the same as wishbone's, stated in its module):
Bt's camber factor (1 + QBZ4 g + QBZ5 |g|); F'y = Gyk * Fy0 in the combined aligning moment;
lambda'_mu = A lambda*_mu / (1 + (A - 1) lambda*_mu) with A = 10; eps = 1e-6 everywhere, eps_K
with the sign of Kya; relaxation lengths from PTX1-3 and PTY1-2 (MF-Tyre's forms).
Axes: ISO W (x heading, y left, z up); kappa = -Vsx/|Vcx|, tan(alpha) = Vsy/|Vcx|; a tyre
mounted on the side it was not measured on is mirrored (alpha, gamma -> -alpha, -gamma in;
Fy, Mz -> -Fy, -Mz out).
"""
import csv
import itertools
import os

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
TIR = os.path.join(HERE, "..", "..", "tires", "205_60R15_mf61.tir")
OUT = os.path.join(HERE, "fixtures", "mf61_205_60R15.csv")
EPS = 1e-6
AMU = 10.0


def read_tir(path):
    """Every KEY = value of the file (numbers as floats, quoted strings as text)."""
    out = {}
    for raw in open(path):
        line = raw.split("$")[0].split("!")[0].strip()
        if not line or line.startswith("[") or "=" not in line:
            continue
        k, v = (s.strip() for s in line.split("=", 1))
        if v.startswith("'"):
            out[k.upper()] = v.strip("'")
        else:
            out[k.upper()] = float(v)
    return out


def mf61(P, Fz, kappa, alpha, gamma, Vcx, Vc):
    """Fx, Fy, Mz, Fx0, Fy0, Kxk, Kya, sigma_kappa, sigma_alpha (arrays)."""
    g = lambda k, d=None: P.get(k, d)  # noqa: E731
    L = lambda k: P.get(k, 1.0)  # noqa: E731  scaling factors default to one
    pp = lambda k: P.get(k, 0.0)  # noqa: E731  pressure terms default to zero
    R0 = g("UNLOADED_RADIUS")
    Fz0p = g("FNOMIN") * L("LFZO")                                  # (4.E1)
    dfz = (Fz - Fz0p) / Fz0p                                       # (4.E2a)
    dpi = (g("INFLPRES", 1.0) - g("NOMPRES", 1.0)) / g("NOMPRES", 1.0)  # (4.E2b)
    sV = np.where(Vcx < 0, -1.0, 1.0)
    a = np.tan(alpha) * sV                                         # (4.E3) alpha*
    y = np.sin(gamma)                                              # (4.E4) gamma*
    cosa = Vcx / (Vc + EPS)                                        # (4.E6)
    lmx, lmy = L("LMUX"), L("LMUY")                                # (4.E7) no LMUV
    lmxp = AMU * lmx / (1 + (AMU - 1) * lmx)                       # (4.E8)
    lmyp = AMU * lmy / (1 + (AMU - 1) * lmy)
    sgn = lambda x: np.where(x < 0, -1.0, 1.0)  # noqa: E731

    def MF(B, C, D, E, x):
        return D * np.sin(C * np.arctan(B * x - E * (B * x - np.arctan(B * x))))

    def MFc(B, C, D, E, x):
        return D * np.cos(C * np.arctan(B * x - E * (B * x - np.arctan(B * x))))

    # --- Fx0, pure longitudinal slip (4.E9)-(4.E18)
    SHx = (g("PHX1") + g("PHX2") * dfz) * L("LHX")
    kx = kappa + SHx
    Cx = g("PCX1") * L("LCX")
    mux = ((g("PDX1") + g("PDX2") * dfz) * (1 + pp("PPX3") * dpi + pp("PPX4") * dpi ** 2)
           * (1 - g("PDX3") * gamma ** 2) * lmx)
    Dx = mux * Fz
    Ex = np.minimum((g("PEX1") + g("PEX2") * dfz + g("PEX3") * dfz ** 2)
                    * (1 - g("PEX4") * sgn(kx)) * L("LEX"), 1.0)
    Kxk = (Fz * (g("PKX1") + g("PKX2") * dfz) * np.exp(g("PKX3") * dfz)
           * (1 + pp("PPX1") * dpi + pp("PPX2") * dpi ** 2) * L("LKX"))
    Bx = Kxk / (Cx * Dx + EPS)
    SVx = Fz * (g("PVX1") + g("PVX2") * dfz) * L("LVX") * lmxp
    Fx0 = MF(Bx, Cx, Dx, Ex, kx) + SVx

    # --- Fy0, pure side slip (4.E19)-(4.E30)
    Kya = (g("PKY1") * Fz0p * (1 + pp("PPY1") * dpi) * (1 - g("PKY3") * np.abs(y))
           * np.sin(g("PKY4") * np.arctan((Fz / Fz0p)
                                          / ((g("PKY2") + g("PKY5") * y ** 2) * (1 + pp("PPY2") * dpi))))
           * L("LKY"))
    Kyap = Kya + EPS * sgn(Kya)
    Kyg0 = Fz * (g("PKY6") + g("PKY7") * dfz) * (1 + pp("PPY5") * dpi) * L("LKYC")
    SVyg = Fz * (g("PVY3") + g("PVY4") * dfz) * y * L("LKYC") * lmyp
    SVy = Fz * (g("PVY1") + g("PVY2") * dfz) * L("LVY") * lmyp + SVyg
    SHy = (g("PHY1") + g("PHY2") * dfz) * L("LHY") + (Kyg0 * y - SVyg) / Kyap
    ay = a + SHy
    Cy = g("PCY1") * L("LCY")
    muy = ((g("PDY1") + g("PDY2") * dfz) * (1 + pp("PPY3") * dpi + pp("PPY4") * dpi ** 2)
           * (1 - g("PDY3") * y ** 2) * lmy)
    Dy = muy * Fz
    Ey = np.minimum((g("PEY1") + g("PEY2") * dfz)
                    * (1 + g("PEY5") * y ** 2 - (g("PEY3") + g("PEY4") * y) * sgn(ay)) * L("LEY"), 1.0)
    By = Kya / (Cy * Dy + EPS)
    Fy0 = MF(By, Cy, Dy, Ey, ay) + SVy

    # --- Fx, combined (4.E50)-(4.E57)
    Bxa = (g("RBX1") + g("RBX3") * y ** 2) * np.cos(np.arctan(g("RBX2") * kappa)) * L("LXAL")
    Cxa, Exa, SHxa = g("RCX1"), np.minimum(g("REX1") + g("REX2") * dfz, 1.0), g("RHX1")
    Gxa = MFc(Bxa, Cxa, 1.0, Exa, a + SHxa) / MFc(Bxa, Cxa, 1.0, Exa, SHxa)
    Fx = Gxa * Fx0

    # --- Fy, combined (4.E58)-(4.E67)
    Byk = (g("RBY1") + g("RBY4") * y ** 2) * np.cos(np.arctan(g("RBY2") * (a - g("RBY3")))) * L("LYKA")
    Cyk, Eyk = g("RCY1"), np.minimum(g("REY1") + g("REY2") * dfz, 1.0)
    SHyk = g("RHY1") + g("RHY2") * dfz
    Gyk = MFc(Byk, Cyk, 1.0, Eyk, kappa + SHyk) / MFc(Byk, Cyk, 1.0, Eyk, SHyk)
    DVyk = muy * Fz * (g("RVY1") + g("RVY2") * dfz + g("RVY3") * y) * np.cos(np.arctan(g("RVY4") * a))
    SVyk = DVyk * np.sin(g("RVY5") * np.arctan(g("RVY6") * kappa)) * L("LVYKA")
    Fy = Gyk * Fy0 + SVyk

    # --- Mz, combined (4.E31)-(4.E49), (4.E71)-(4.E78)
    SHt = g("QHZ1") + g("QHZ2") * dfz + (g("QHZ3") + g("QHZ4") * dfz) * y
    at = a + SHt
    Bt = ((g("QBZ1") + g("QBZ2") * dfz + g("QBZ3") * dfz ** 2)
          * (1 + g("QBZ4") * y + g("QBZ5") * np.abs(y)) * L("LKY") / lmy)
    Ct = g("QCZ1")
    Dt0 = Fz * (R0 / Fz0p) * (g("QDZ1") + g("QDZ2") * dfz) * (1 - pp("PPZ1") * dpi) * L("LTR") * sV
    Dt = Dt0 * (1 + g("QDZ3") * np.abs(y) + g("QDZ4") * y ** 2)
    Et = np.minimum((g("QEZ1") + g("QEZ2") * dfz + g("QEZ3") * dfz ** 2)
                    * (1 + (g("QEZ4") + g("QEZ5") * y) * (2 / np.pi) * np.arctan(Bt * Ct * at)), 1.0)
    ar = a + SHy + SVy / Kyap
    Br = g("QBZ9") * L("LKY") / lmy + g("QBZ10") * By * Cy
    Dr = (Fz * R0 * ((g("QDZ6") + g("QDZ7") * dfz) * L("LRES")
                     + ((g("QDZ8") + g("QDZ9") * dfz) * (1 + pp("PPZ2") * dpi)
                        + (g("QDZ10") + g("QDZ11") * dfz) * np.abs(y)) * y * L("LKZC"))
          * lmy * sV * cosa)
    r = Kxk / Kyap * kappa
    ateq = np.sqrt(at ** 2 + r ** 2) * sgn(at)
    areq = np.sqrt(ar ** 2 + r ** 2) * sgn(ar)
    t = MFc(Bt, Ct, Dt, Et, ateq) * cosa
    Mzr = Dr * np.cos(np.arctan(Br * areq))
    s = R0 * (g("SSZ1") + g("SSZ2") * (Fy / Fz0p) + (g("SSZ3") + g("SSZ4") * dfz) * y) * L("LS")
    Mz = -t * (Gyk * Fy0) + Mzr + s * Fx

    # --- relaxation lengths
    sk = Fz * (g("PTX1") + g("PTX2") * dfz) * np.exp(-g("PTX3") * dfz) * (R0 / Fz0p) * L("LSGKP")
    sa = (g("PTY1") * np.sin(2 * np.arctan(Fz / (g("PTY2") * Fz0p))) * (1 - g("PKY3") * np.abs(y))
          * R0 * L("LFZO") * L("LSGAL"))
    return Fx, Fy, Mz, Fx0, Fy0, Kxk, Kya, sk, sa


def main():
    P = read_tir(TIR)
    measured_left = str(P.get("TYRESIDE", "LEFT")).upper() == "LEFT"
    grid = list(itertools.product(
        [300.0, 3880.0, 9000.0],                           # Fz, N
        [-0.6, -0.01, 0.0, 0.004, 0.3],                    # kappa
        [-0.35, -0.004, 0.0, 0.01, 0.12],                  # alpha, rad
        [-0.07, 0.0, 0.03],                                # gamma, rad
        [(25.0, 25.3), (0.4, 0.5), (-3.0, 3.1)],          # (Vcx, |Vc|), m/s
        [True, False],                                     # mounted on the left
    ))
    Fz = np.array([g[0] for g in grid])
    kappa = np.array([g[1] for g in grid])
    alpha = np.array([g[2] for g in grid])
    gamma = np.array([g[3] for g in grid])
    Vcx = np.array([g[4][0] for g in grid])
    Vc = np.array([g[4][1] for g in grid])
    left = np.array([g[5] for g in grid])
    # A tyre on the other side than it was measured on: mirrored.
    m = np.where(left == measured_left, 1.0, -1.0)
    Fx, Fy, Mz, Fx0, Fy0, Kxk, Kya, sk, sa = mf61(P, Fz, kappa, m * alpha, m * gamma, Vcx, Vc)
    Fy, Mz, Fy0 = m * Fy, m * Mz, m * Fy0
    os.makedirs(os.path.dirname(OUT), exist_ok=True)
    with open(OUT, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["fz_n", "kappa", "alpha_rad", "gamma_rad", "vcx_mps", "vc_mps", "left",
                    "fx_n", "fy_n", "mz_nm", "fx0_n", "fy0_n", "kxk_n", "kya_n_per_rad",
                    "sigma_kappa_m", "sigma_alpha_m"])
        for i in range(len(grid)):
            w.writerow(["%.17g" % v for v in (Fz[i], kappa[i], alpha[i], gamma[i], Vcx[i], Vc[i])]
                       + [int(left[i])]
                       + ["%.17g" % v for v in (Fx[i], Fy[i], Mz[i], Fx0[i], Fy0[i], Kxk[i],
                                                 Kya[i], sk[i], sa[i])])
    print(f"wrote {OUT}: {len(grid)} points")


if __name__ == "__main__":
    main()
