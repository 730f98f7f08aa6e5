"""Maalej's (1988) closed-form suspension derivatives (camber.symbolic.kinematics.maalej).

Source: digest maalej1988_part1.md sections 5.1-5.8 (thesis section 3.3, Eqs. 3.23-3.69).

* The numbers of the digest's section 5.8 are the primary tests.
* Every formula is also checked against an independent position-level model written here: the
  exact nonlinear loop-closure equations, solved with scipy's fsolve, then central differences.
  That model shares no code with the module.
"""

from __future__ import annotations

import ast
import math
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from scipy.optimize import fsolve

from camber.symbolic.errors import CamberError
from camber.symbolic.kinematics import maalej
from camber.symbolic.kinematics.maalej import (
    node_updates_2d, node_updates_3d, sla_2d_instant_centre, sla_2d_matrices, sla_2d_spring,
    sla_2d_vectorial, sla_3d_derivatives, sla_3d_matrices, sla_3d_spring)

H_FD = 1e-6          # central-difference step
TOL_FD = 1e-6        # agreement of closed form and finite differences

# -- section 5.8 geometries (inches, SAE body frame) -------------------------------------------
GEOM_2D = {"A": (12, 5), "B": (22, 4), "C": (24, -10), "D": (10, -9), "O": (27, -20),
           "F": (16, 8)}
GEOM_2D["E"] = tuple(sp.Rational(GEOM_2D["D"][i]) + sp.Rational(3, 5) * (GEOM_2D["C"][i] - GEOM_2D["D"][i])
                     for i in range(2))          # E = D + 0.6 (C - D)

GEOM_3D_EXACT = {"A": (6, 14, 6), "B": (-6, 14, 5), "C": (0, 12, -8), "D": (5, 14, -6),
                 "E": (0, 24, 5), "F": (0, 26, -9), "G": (sp.Rational(11, 2), 25, sp.Rational(-13, 2)),
                 "O": (0, 28, -20), "Q": (0, 18, 10)}
# floats keep the SymPy arithmetic fast; GEOM_3D_EXACT is used once, to show exact input works
GEOM_3D = {k: tuple(float(c) for c in v) for k, v in GEOM_3D_EXACT.items()}
T_H_3D = 0.55        # H = C + 0.55 (F - C)

EXPECTED_2D = {"dy_dz": -0.051042, "dy_droll": 18.621875, "dcamber_dz": 0.002083,
               "dcamber_droll": 1.056250, "dL_dz": 0.592387, "dL_droll": 15.994448}
EXPECTED_J = np.array([[0.069359, 1.942054, 5.2, -28.0],
                       [-0.088115, 17.532787, 0.0, 0.0],
                       [0.003365, 0.094234, -0.05, 1.0],
                       [-0.001537, 0.956967, 0.0, 0.0]])
EXPECTED_DL_3D = np.array([0.542447, 15.188517, 0.0, 0.0])


def on_line(P, K, t):
    return tuple(float(P[i]) + t * (float(K[i]) - float(P[i])) for i in range(len(P)))


def H_of(g, t=T_H_3D):
    return on_line(g["C"], g["F"], t)


def f(x) -> float:
    return float(sp.N(x, 30))


def fmat(M) -> np.ndarray:
    return np.array(sp.Matrix(M).evalf(30).tolist(), dtype=float)


KEYS_2D = ("dy_dz", "dy_droll", "dcamber_dz", "dcamber_droll")


def args2(g):
    return tuple(g[n] for n in "ABCDO")


def args3(g):
    return tuple(g[n] for n in "ABCDEFGO")


# -- independent position-level models (exact loop closure; no module formulas) ----------------
def rot2(a):
    return np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])


def exact_2d(g, z, roll, guess=(0.0, 0.0)):
    """Node positions after body bounce z and roll (about the origin) with both links rigid.

    The knuckle rotates phi_i about O' and translates (y, 0), so O' stays on the ground.
    E moves rigidly with link CD.
    """
    P = {k: np.array([float(c) for c in v]) for k, v in g.items()}
    Rb = rot2(roll)
    body = {k: Rb @ P[k] + np.array([0.0, z]) for k in ("A", "D", "F")}
    LAB = np.linalg.norm(P["B"] - P["A"])
    LCD = np.linalg.norm(P["C"] - P["D"])

    def knuckle(u, k):
        return P["O"] + rot2(u[1]) @ (P[k] - P["O"]) + np.array([u[0], 0.0])

    def res(u):
        return [np.linalg.norm(knuckle(u, "B") - body["A"]) - LAB,
                np.linalg.norm(knuckle(u, "C") - body["D"]) - LCD]

    u = fsolve(res, guess, xtol=1e-13, full_output=True)[0]   # converged when res is ~0
    assert np.max(np.abs(res(u))) < 1e-11
    B1, C1 = knuckle(u, "B"), knuckle(u, "C")
    # link CD's rotation carries E along
    dC0, dC1 = P["C"] - P["D"], C1 - body["D"]
    beta = math.atan2(dC1[1], dC1[0]) - math.atan2(dC0[1], dC0[0])
    E1 = body["D"] + rot2(beta) @ (P["E"] - P["D"])
    return {"y": u[0], "camber": u[1], "L": np.linalg.norm(E1 - body["F"]),
            "A": body["A"], "D": body["D"], "F": body["F"], "B": B1, "C": C1, "E": E1,
            "O": P["O"] + np.array([u[0], 0.0])}


def fd_2d(g):
    """Central differences of y, camber and L with respect to bounce and roll."""
    out = {}
    for mode, (dz, dr) in {"dz": (1.0, 0.0), "droll": (0.0, 1.0)}.items():
        p = exact_2d(g, H_FD * dz, H_FD * dr)
        m = exact_2d(g, -H_FD * dz, -H_FD * dr)
        out[f"dy_{mode}"] = (p["y"] - m["y"]) / (2 * H_FD)
        out[f"dcamber_{mode}"] = (p["camber"] - m["camber"]) / (2 * H_FD)
        out[f"dL_{mode}"] = (p["L"] - m["L"]) / (2 * H_FD)
    return out


def Rx(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def Ry(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def Rz(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


LINKS_3D = (("A", "E"), ("C", "F"), ("D", "G"), ("B", "E"))


def exact_3d(g, modes, t_H=T_H_3D):
    """Exact 3-D SLA pose for body modes (z, roll, pitch, yaw).

    The body pose is R_z(psi) R_y(theta) R_x(phi) about the origin, plus bounce z. The knuckle
    pose is R_z(delta) R_x(phi_i) about O', plus translation (x, y, 0): O' keeps its vertical
    coordinate. The four links AE, CF, DG, BE keep their lengths. H = C + t_H (F - C) rides on
    link CF.
    """
    z, roll, pitch, yaw = modes
    P = {k: np.array([float(c) for c in v]) for k, v in g.items()}
    Rb = Rz(yaw) @ Ry(pitch) @ Rx(roll)
    body = {k: Rb @ P[k] + np.array([0.0, 0.0, z]) for k in ("A", "B", "C", "D", "Q")}
    lengths = [np.linalg.norm(P[o] - P[i]) for i, o in LINKS_3D]

    def knuckle(u, k):
        return P["O"] + Rz(u[2]) @ Rx(u[3]) @ (P[k] - P["O"]) + np.array([u[0], u[1], 0.0])

    def res(u):
        return [np.linalg.norm(knuckle(u, o) - body[i]) - L for (i, o), L in zip(LINKS_3D, lengths)]

    u = fsolve(res, np.zeros(4), xtol=1e-13, full_output=True)[0]
    assert np.max(np.abs(res(u))) < 1e-11
    nodes = dict(body)
    for k in ("E", "F", "G"):
        nodes[k] = knuckle(u, k)
    nodes["H"] = nodes["C"] + t_H * (nodes["F"] - nodes["C"])
    nodes["O"] = P["O"] + np.array([u[0], u[1], 0.0])
    return u, np.linalg.norm(nodes["H"] - nodes["Q"]), nodes


def fd_3d(g, t_H=T_H_3D):
    """Central differences: the 4x4 knuckle Jacobian and the 4 spring-length derivatives."""
    J = np.zeros((4, 4))
    dL = np.zeros(4)
    for m in range(4):
        e = np.zeros(4)
        e[m] = H_FD
        up, Lp, _ = exact_3d(g, e, t_H)
        um, Lm, _ = exact_3d(g, -e, t_H)
        J[:, m] = (up - um) / (2 * H_FD)
        dL[m] = (Lp - Lm) / (2 * H_FD)
    return J, dL


# perturbed geometries (fixed, non-degenerate)
def _perturb(g, scale, seed):
    rng = np.random.default_rng(seed)
    return {k: tuple(float(c) + scale * rng.uniform(-1, 1) for c in v) for k, v in g.items()}


GEOM_2D_B = _perturb({k: GEOM_2D[k] for k in "ABCDOF"}, 1.5, 7)
GEOM_2D_B["E"] = tuple(np.add(on_line(GEOM_2D_B["D"], GEOM_2D_B["C"], 0.4), (0.7, 1.3)))  # off CD line
GEOM_3D_B = _perturb(GEOM_3D, 1.0, 11)


# -- 1. section 5.8, 2-D: the six numbers -------------------------------------------------------
def test_2d_table_section_5_8():
    g = GEOM_2D
    d = sla_2d_vectorial(*args2(g))
    s = sla_2d_spring(*args2(g), g["E"], g["F"])
    got = {**{k: f(d[k]) for k in KEYS_2D}, "dL_dz": f(s["dL_dz"]), "dL_droll": f(s["dL_droll"])}
    for k, v in EXPECTED_2D.items():
        assert round(got[k], 6) == pytest.approx(v, abs=1e-12), k


def test_2d_exact_values_section_5_8():
    # with integer input the result is exact: O35 = (507, -44.5), so dphi_i/dz = 1/480
    d = sla_2d_vectorial(*args2(GEOM_2D))
    assert sp.nsimplify(sp.N(d["dcamber_dz"], 40), rational=True) == sp.Rational(1, 480)
    assert sp.nsimplify(sp.N(d["dy_dz"], 40), rational=True) == sp.Rational(-49, 960)
    assert sp.nsimplify(sp.N(d["dcamber_droll"], 40), rational=True) == sp.Rational(507, 480)


@pytest.mark.parametrize("g", [GEOM_2D, GEOM_2D_B], ids=["sec5.8", "perturbed"])
def test_2d_against_exact_loop_closure(g):
    fd = fd_2d(g)
    d = sla_2d_vectorial(*args2(g))
    s = sla_2d_spring(*args2(g), g["E"], g["F"])
    for k in KEYS_2D:
        assert f(d[k]) == pytest.approx(fd[k], abs=TOL_FD, rel=1e-7), k
    for k in ("dL_dz", "dL_droll"):
        assert f(s[k]) == pytest.approx(fd[k], abs=TOL_FD, rel=1e-7), k


def test_2d_fd_reproduces_table():
    """The independent model alone reproduces the digest's 'Numerical' column."""
    fd = fd_2d(GEOM_2D)
    for k, v in EXPECTED_2D.items():
        assert fd[k] == pytest.approx(v, abs=1.5e-6), k


def test_2d_matrices_equation_3_28():
    g = GEOM_2D
    a, rhs = sla_2d_matrices(*args2(g))
    assert a.shape == (2, 2) and rhs.shape == (2, 2)
    d = sla_2d_vectorial(*args2(g))
    # the derivatives solve (3.28) for each mode column: a [p_i, ydot_i] = rhs [p, zdot]
    for col, (pi, yi) in ((0, ("dcamber_droll", "dy_droll")), (1, ("dcamber_dz", "dy_dz"))):
        lhs = fmat(a) @ np.array([f(d[pi]), f(d[yi])])
        assert np.allclose(lhs, fmat(rhs)[:, col], atol=1e-12)
    # link AB row: c1 = (yB - yA)/L1 = 10/sqrt(101); a11 = (yB - yO') s1 - (zB - zO') c1
    L1 = math.sqrt(101)
    c1, s1 = 10 / L1, -1 / L1
    assert fmat(a)[0] == pytest.approx([(22 - 27) * s1 - (4 + 20) * c1, c1])
    assert fmat(rhs)[0] == pytest.approx([12 * s1 - 5 * c1, s1])


# -- 2. instantaneous-centre method, signed -----------------------------------------------------
def _random_2d_geometries(n, seed):
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        side = 1 if len(out) % 2 == 0 else -1       # right and left (mirrored) corners
        A = (side * rng.uniform(5, 15), rng.uniform(0, 10))
        D = (side * rng.uniform(5, 15), rng.uniform(-15, -5))
        B = (side * rng.uniform(18, 26), A[1] + rng.uniform(-5, 5))
        C = (side * rng.uniform(18, 28), D[1] + rng.uniform(-5, 5))
        O = (side * rng.uniform(24, 32), rng.uniform(-25, -15))
        # keep away from parallel arms and O35 on the vertical through O'
        u, v = np.subtract(B, A), np.subtract(C, D)
        cr = u[0] * v[1] - u[1] * v[0]
        if abs(cr) < 0.05 * np.linalg.norm(u) * np.linalg.norm(v):
            continue
        t = ((D[0] - A[0]) * v[1] - (D[1] - A[1]) * v[0]) / cr
        y35 = A[0] + t * u[0]
        if abs(y35 - O[0]) < 5 or abs(y35) < 1:
            continue
        out.append({"A": A, "B": B, "C": C, "D": D, "O": O})
    return out


@pytest.mark.parametrize("g", [GEOM_2D, GEOM_2D_B] + _random_2d_geometries(6, 3))
def test_instant_centre_equals_vectorial_signed(g):
    v = sla_2d_vectorial(*args2(g))
    ic = sla_2d_instant_centre(*args2(g))
    for k in KEYS_2D:
        assert f(ic[k]) == pytest.approx(f(v[k]), rel=1e-9, abs=1e-12), k
    # O35 lies on both arm lines
    y35, z35 = (f(c) for c in ic["O35"])
    for P, K in (("A", "B"), ("D", "C")):
        (yP, zP), (yK, zK) = g[P], g[K]
        assert (yK - yP) * (z35 - zP) - (zK - zP) * (y35 - yP) == pytest.approx(0, abs=1e-8)
    # O13 (roll) is on the vertical through O' and on the line O15 (origin) - O35
    y13, z13 = (f(c) for c in ic["O13_roll"])
    assert y13 == pytest.approx(g["O"][0])
    assert y13 * z35 - z13 * y35 == pytest.approx(0, abs=1e-8)


def test_instant_centre_section_5_8_values():
    ic = sla_2d_instant_centre(*args2(GEOM_2D))
    assert ic["O35"] == (507, sp.Rational(-89, 2))
    assert ic["O13_bounce"] == (27, sp.Rational(-89, 2))
    assert ic["dcamber_dz"] == sp.Rational(1, 480)
    assert ic["dy_droll"] == pytest.approx(18.621875, abs=1e-12)


def test_instant_centre_equals_vectorial_symbolically():
    sy = {n: sp.symbols(f"y_{n} z_{n}", real=True) for n in "ABCDO"}
    args = tuple(sy[n] for n in "ABCDO")
    v, ic = sla_2d_vectorial(*args), sla_2d_instant_centre(*args)
    for k in KEYS_2D:
        assert sp.cancel(sp.together(v[k] - ic[k])) == 0, k


# -- 3. 2-D spring: j and k forms ----------------------------------------------------------------
def test_2d_j_and_k_forms_agree_symbolically():
    sy = {n: sp.symbols(f"y_{n} z_{n}", real=True) for n in "ABCDOEF"}
    s = sla_2d_spring(*(sy[n] for n in "ABCDOEF"))
    assert sp.cancel(sp.together(s["da_dz_j"] - s["da_dz_k"])) == 0
    assert sp.cancel(sp.together(s["da_droll_j"] - s["da_droll_k"])) == 0
    # ... and they are not trivially the same expression
    assert s["da_dz_j"] != s["da_dz_k"]


@pytest.mark.parametrize("g", _random_2d_geometries(4, 21))
def test_2d_j_and_k_forms_agree_random(g):
    g = dict(g, E=on_line(g["D"], g["C"], 0.5), F=(g["A"][0] + 3, 8.0))
    s = sla_2d_spring(*args2(g), g["E"], g["F"])
    assert f(s["da_dz_j"]) == pytest.approx(f(s["da_dz_k"]), rel=1e-9, abs=1e-13)
    assert f(s["da_droll_j"]) == pytest.approx(f(s["da_droll_k"]), rel=1e-9, abs=1e-13)


def test_2d_link_rate_against_exact():
    """da/dz and da/dphi are the rotation rates of link CD in the exact model."""
    g = GEOM_2D_B
    s = sla_2d_spring(*args2(g), g["E"], g["F"])

    def angle(r):
        d = r["C"] - r["D"]
        return math.atan2(d[1], d[0])

    for key, (dz, dr) in (("da_dz_k", (1, 0)), ("da_droll_k", (0, 1))):
        p, m = exact_2d(g, H_FD * dz, H_FD * dr), exact_2d(g, -H_FD * dz, -H_FD * dr)
        assert f(s[key]) == pytest.approx((angle(p) - angle(m)) / (2 * H_FD), abs=TOL_FD)


# -- 4. 3-D SLA ------------------------------------------------------------------------------
def test_3d_matrix_section_5_8():
    J = fmat(sla_3d_derivatives(*args3(GEOM_3D_EXACT)))
    assert J.shape == (4, 4)
    assert np.array_equal(np.round(J, 6) + 0.0, EXPECTED_J)
    # the yaw column is (-y_O', x_O', 1, 0)
    assert J[:, 3] == pytest.approx([-28.0, 0.0, 1.0, 0.0], abs=1e-12)


@pytest.mark.parametrize("g", [GEOM_3D, GEOM_3D_B], ids=["sec5.8", "perturbed"])
def test_3d_against_exact_loop_closure(g):
    J_fd, dL_fd = fd_3d(g)
    J = fmat(sla_3d_derivatives(*args3(g)))
    assert np.max(np.abs(J - J_fd)) < TOL_FD * max(1.0, np.max(np.abs(J)) / 10)
    assert np.allclose(J, J_fd, rtol=1e-7, atol=TOL_FD)
    for method in ("closed_form", "cramer"):
        sp3 = sla_3d_spring(g["C"], g["F"], H_of(g), g["Q"], g["O"], sla_3d_derivatives(*args3(g)),
                            method=method)
        assert np.allclose(fmat(sp3["dL"]).ravel(), dL_fd, rtol=1e-7, atol=TOL_FD), method


def test_3d_fd_reproduces_table():
    J_fd, dL_fd = fd_3d(GEOM_3D)
    assert np.allclose(J_fd, EXPECTED_J, atol=1.5e-6)
    assert np.allclose(dL_fd, EXPECTED_DL_3D, atol=1.5e-6)


def test_3d_spring_section_5_8():
    g = GEOM_3D
    J = sla_3d_derivatives(*args3(g))
    res = sla_3d_spring(g["C"], g["F"], H_of(g), g["Q"], g["O"], J)
    dL = fmat(res["dL"]).ravel()
    assert np.array_equal(np.round(dL, 6) + 0.0, EXPECTED_DL_3D)
    assert [f(res[k]) for k in ("dL_dz", "dL_droll", "dL_dpitch", "dL_dyaw")] == pytest.approx(dL)
    assert res["a"].shape == (3, 4) and res["b"].shape == (3, 4)


@pytest.mark.parametrize("g", [GEOM_3D, GEOM_3D_B], ids=["sec5.8", "perturbed"])
def test_3d_spring_closed_form_equals_thesis_cramer(g):
    J = sla_3d_derivatives(*args3(g))
    args = (g["C"], g["F"], H_of(g), g["Q"], g["O"], J)
    ref = sla_3d_spring(*args)
    d = np.subtract(g["F"], g["C"])
    b = fmat(ref["b"])
    a = fmat(ref["a"])
    assert np.allclose(d @ b, 0, atol=1e-12)            # b_m . d = 0 (CF link constraint)
    assert np.allclose(d @ a, 0, atol=1e-12)            # (3.64): no spin about CF
    assert np.allclose(np.cross(a.T, d), b.T, atol=1e-12)   # solves the skew system (3.62)
    for elim in ("auto", "x", "y", "z"):
        if elim != "auto" and abs(d["xyz".index(elim)]) < 1e-12:
            continue                                      # d_x = 0 for the section 5.8 geometry
        alt = sla_3d_spring(*args, method="cramer", eliminate=elim)
        assert np.allclose(fmat(alt["a"]), a, atol=1e-12), elim
        assert np.allclose(fmat(alt["dL"]), fmat(ref["dL"]), atol=1e-12), elim


def test_3d_link_rate_against_exact():
    """The rates a of link CF equal the angular velocity of link CF in the exact model (no spin)."""
    g = GEOM_3D_B
    res = sla_3d_spring(g["C"], g["F"], H_of(g), g["Q"], g["O"], sla_3d_derivatives(*args3(g)))
    a = fmat(res["a"])
    d0 = np.subtract(g["F"], g["C"]).astype(float)
    for m in range(4):
        e = np.zeros(4)
        e[m] = H_FD
        dp = exact_3d(g, e)[2]
        dm = exact_3d(g, -e)[2]
        ddot = ((dp["F"] - dp["C"]) - (dm["F"] - dm["C"])) / (2 * H_FD)
        # the link direction's rate is a x d; a is its spin-free part
        assert np.allclose(np.cross(a[:, m], d0), ddot, atol=TOL_FD), m


def test_3d_yaw_column_random_geometries():
    rng = np.random.default_rng(5)
    for _ in range(4):
        g = {k: tuple(float(c) + rng.uniform(-1.5, 1.5) for c in v) for k, v in GEOM_3D.items()}
        J = fmat(sla_3d_derivatives(*args3(g)))
        xO, yO, _ = g["O"]
        assert J[:, 3] == pytest.approx([-yO, xO, 1.0, 0.0], abs=1e-10)


def test_3d_matrices_rows():
    g = GEOM_3D
    S, Q = sla_3d_matrices(*args3(g))
    S, Q = fmat(S), fmat(Q)
    # row 1, link AE: (l, m, n) = (E - A)/|E - A| = (-6, 10, -1)/sqrt(137); O' = (0, 28, -20)
    l, m, n = np.array([-6, 10, -1]) / math.sqrt(137)
    assert S[0] == pytest.approx([l, m, -(24 - 28) * l + (0 - 0) * m, -(5 + 20) * m + (24 - 28) * n])
    assert Q[0] == pytest.approx([n, -6 * m + 14 * n, 6 * l - 6 * n, -14 * l + 6 * m])
    # the Cramer solution equals S^-1 Q
    J = fmat(sla_3d_derivatives(*args3(g)))
    assert np.allclose(J, np.linalg.solve(S, Q), atol=1e-12)


# -- 5. symbolic use -----------------------------------------------------------------------------
def test_2d_symbolic_then_substitute():
    sy = {n: sp.symbols(f"y_{n} z_{n}", real=True) for n in "ABCDOEF"}
    d = sla_2d_vectorial(*(sy[n] for n in "ABCDO"))
    s = sla_2d_spring(*(sy[n] for n in "ABCDOEF"))
    assert all(isinstance(v, sp.Expr) and v.free_symbols for v in d.values())
    subs = {c: v for n in "ABCDOEF" for c, v in zip(sy[n], GEOM_2D[n])}
    got = {**{k: d[k] for k in KEYS_2D}, "dL_dz": s["dL_dz"], "dL_droll": s["dL_droll"]}
    for k, v in EXPECTED_2D.items():
        assert round(f(got[k].subs(subs)), 6) == pytest.approx(v, abs=1e-12), k
    assert sy["E"][0] in s["dL_dz"].free_symbols


def test_3d_symbolic_then_substitute():
    sy = {n: sp.symbols(f"x_{n} y_{n} z_{n}", real=True) for n in "ABCDEFGOQ"}
    J = sla_3d_derivatives(*(sy[n] for n in "ABCDEFGO"))
    assert sy["G"][0] in J[0, 0].free_symbols
    subs = {c: sp.Float(v, 30) for n in "ABCDEFGOQ" for c, v in zip(sy[n], GEOM_3D[n])}
    Jn = J.xreplace(subs)
    assert np.array_equal(np.round(fmat(Jn), 6) + 0.0, EXPECTED_J)
    # spring with a symbolic body attachment Q, numeric elsewhere
    g = GEOM_3D
    res = sla_3d_spring(g["C"], g["F"], H_of(g), sy["Q"], g["O"], Jn)
    assert res["dL_droll"].free_symbols == set(sy["Q"])
    dL = res["dL"].xreplace({c: sp.Float(v) for c, v in zip(sy["Q"], g["Q"])})
    assert np.array_equal(np.round(fmat(dL).ravel(), 6) + 0.0, EXPECTED_DL_3D)


# -- 6. node updates ---------------------------------------------------------------------------
def test_node_updates_2d_first_order():
    g = GEOM_2D_B
    eps = (1e-5, 2e-5)                    # (dz, droll)
    upd = node_updates_2d(*args2(g), *eps, E=g["E"], F=g["F"])
    exact = exact_2d(g, *eps)
    for k in "ABCDEFO":
        delta = exact[k] - np.array(g[k], dtype=float)
        got = np.array([f(c) for c in upd[k]])
        assert np.max(np.abs(delta)) > 1e-5                # the motion is first order ...
        assert np.allclose(got, delta, rtol=0, atol=5e-8), k   # ... and the update gets it right
    assert f(upd["camber"]) == pytest.approx(exact["camber"], abs=1e-8)


def test_node_updates_3d_first_order():
    g = GEOM_3D_B
    J = sla_3d_derivatives(*args3(g))
    H = H_of(g)
    a = sla_3d_spring(g["C"], g["F"], H, g["Q"], g["O"], J)["a"]
    inc = (1e-5, 2e-5, -1.5e-5, 1e-5)
    upd = node_updates_3d({k: g[k] for k in "ABCDQ"}, {k: g[k] for k in "EFG"}, g["O"], J, inc,
                          spring=(g["C"], H, a))
    u, _, nodes = exact_3d(g, inc)
    ref = dict(g, H=H)
    for k in "ABCDQEFGHO":
        delta = nodes[k] - np.array(ref[k], dtype=float)
        got = np.array([f(c) for c in upd[k]])
        assert np.max(np.abs(delta)) > 1e-5
        assert np.allclose(got, delta, rtol=0, atol=5e-8), k
    assert np.allclose([f(c) for c in upd["knuckle"]], u, rtol=0, atol=5e-8)
    assert np.max(np.abs(u)) > 1e-4


# -- 7. API hygiene -----------------------------------------------------------------------------
def test_bad_input_raises_camber_error():
    g = GEOM_3D
    with pytest.raises(CamberError, match="point B"):
        sla_2d_vectorial((0, 0), (1, 2, 3), (0, 1), (1, 1), (2, 2))
    with pytest.raises(CamberError, match="method"):
        sla_3d_spring(g["C"], g["F"], H_of(g), g["Q"], g["O"], sp.eye(4), method="lsq")
    with pytest.raises(CamberError, match="4x4"):
        sla_3d_spring(g["C"], g["F"], H_of(g), g["Q"], g["O"], sp.eye(3))
    with pytest.raises(CamberError, match="increments"):
        node_updates_3d({}, {}, g["O"], sp.eye(4), (1, 2))


def test_module_imports_only_sympy_and_stdlib():
    import sys
    tree = ast.parse(Path(maalej.__file__).read_text())
    roots = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            roots |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            roots.add("." if node.level else node.module.split(".")[0])
    allowed = {"sympy", "__future__", "."} | set(sys.stdlib_module_names)
    assert roots <= allowed, roots - allowed
    assert "numpy" not in roots and "casadi" not in roots
