#!/usr/bin/env python
"""Benchmark: double-wishbone parallel-travel sweep with derivatives, camber vs NumPy + SciPy fsolve.

The work: one double-wishbone corner (the front-left corner of ``GEOMETRY`` below, a copy of a
test geometry, mm) swept in parallel travel over +-80 mm at N points (N = 201 and N = 2001).  At
every point: the knuckle pose, camber, toe, contact point (x, y, body axes), spring length, and
the derivatives of those five quantities with respect to the six pose parameters
``(travel, rack, bounce, roll, pitch, yaw)``, in the ``"rig"`` mode (the sixth equation is
wheel-centre height = travel).

camber: ``CompiledCorner.solve("rig", P)`` (Newton, ``casadi.rootfinder``, continued outward from
the design position by ``mapaccum``), ``outputs(Q, P)`` and ``derivatives("rig", Q, P)``
(implicit-function theorem, dq/dp = -G_q^-1 G_p, from CasADi's exact Jacobians).  Reported apart:

* ``build``: the symbolic corner, ``KinematicCorner(...)`` (SymPy; the first in the process);
* ``compile``: ``CompiledCorner(corner)`` (SymPy -> CasADi translation, design check);
* ``first call``: the first solve + outputs + derivatives on a fresh ``CompiledCorner`` for this N
  (it builds the Newton rootfinder, the ``mapaccum`` sweeps for this N and the derivative
  functions);
* ``warm``: the same three calls again, median of ``--repeats`` (default 5).

The headline ``ratio`` uses the warm time; ``ratio_cold`` divides by build + compile + first call
(what a fresh process doing only this sweep pays).

Baseline, what an engineer writes by hand without camber (``HandWrittenCorner`` below, written
from the closure.py docstring, not from camber's code; hardpoints taken straight from the dict,
mm -> m): the knuckle pose ``X = W0 + t + R (X0 - W0)`` with ``R = Rz(r_z) Ry(r_y) Rx(r_x)``,
residuals = the five link lengths (upper front/rear, lower front/rear, tie rod; the rack moves
``tie_rod_inner`` along +y) and ``t_z - travel``; solved per point with ``scipy.optimize.fsolve``
(MINPACK hybrd, finite-difference Jacobian, ``xtol=1e-12``, unknowns offset by 1 so that MINPACK's
relative difference step is sane at the design position) warm-started from the previous point;
the same outputs (contact point = lowest point of the wheel circle along the ground normal,
spring_lower turning with the lower arm about its pivot axis); derivatives by central finite
differences (step ``--fd-step``, default 1e-5 m or rad), re-solving at p +- h warm-started from the
point's own solution.

The six parameters: bounce, roll, pitch and yaw do not enter the rig-mode closure equations, so
the pose does not depend on them and the derivatives of camber, toe and spring length with respect
to them are exactly 0.  The contact point is the exception: it is the lowest point of the wheel
along the ground normal, which in body axes is ``Rb^T e_z`` and tilts with roll and pitch
(d contact_x / d pitch is about the wheel radius).  So both sides compute the full 6-column
Jacobian (camber has no other option), and the baseline is timed in two variants:

* ``structured`` (headline; favours the baseline): re-solve at p +- h for travel and rack only, and
  take the body-mode differences of the outputs at the fixed pose (an engineer who knows the
  closure does not involve the body modes);
* ``full`` (``ratio_full``; skip with ``--no-full``): re-solve at p +- h for all six parameters,
  the generic finite-difference Jacobian.  The extra solves are cheap (they start at the solution).

Agreement: ``max_abs_camber_diff`` = max over the sweep of |camber angle from camber - camber angle
from the baseline| (rad);
``max_rel_derivative_diff`` = max over the (quantity, parameter) columns that are not identically
0 of max_i |d_camber - d_fd| / max_i |d_fd| (each derivative curve normalised by its own largest
value along the sweep; element-wise relative errors blow up where a curve crosses zero, e.g. bump
steer); the identically-0 columns are compared in absolute terms.  Measured: about 2e-14 and a few
1e-9 at the default step (it scales as h^2: the FD truncation error; 100 x larger at h = 1e-4).

Not timed: the ground-mode derivative table (``suspension_derivatives``) at one operating point is
one Newton solve and one derivative evaluation per corner, too small to time meaningfully.

Ends with one line of JSON (see /work/shared/DESIGN.md, "Benchmarks"); headline fields are for
the largest N (2001 by default), ``nN_*`` fields per size.

    python benchmarks/bench_kinematics.py [--points 201 2001] [--repeats 5] [--fd-step 1e-5] [--no-full]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import statistics
import sys
import tempfile
import time

_OWN_CACHE = None
if not os.environ.get("CAMBER_CACHE_DIR"):
    _OWN_CACHE = tempfile.mkdtemp(prefix="camber-bench-cache-")
    os.environ["CAMBER_CACHE_DIR"] = _OWN_CACHE

import numpy as np  # noqa: E402
from scipy.optimize import fsolve  # noqa: E402

from camber.codegen.kinematics import CompiledCorner  # noqa: E402
from camber.symbolic.kinematics import POSE_PARAMETERS, KinematicCorner, geometry_from_dict  # noqa: E402

#: A double-wishbone front axle (mm); the benchmark uses its left corner (FL).
GEOMETRY = {
    "geometry": {"name": "bench", "source": "camber benchmark geometry (test double wishbone)",
                 "length_unit": "mm"},
    "vehicle": {"cg": [-1300, 0, 550], "brake_front_fraction": 0.65, "drive_front_fraction": 0.0},
    "front": {
        "type": "double_wishbone",
        "wheel_radius": 310,
        "camber_deg": 0,
        "toe_deg": 0,
        "hardpoints": {
            "lower_front": [200, 350, 150],
            "lower_rear": [-200, 350, 170],
            "lower_outer": [0, 720, 140],
            "upper_front": [150, 450, 520],
            "upper_rear": [-150, 450, 530],
            "upper_outer": [-10, 660, 540],
            "tie_rod_inner": [-120, 330, 200],
            "tie_rod_outer": [-130, 700, 190],
            "wheel_centre": [0, 780, 310],
            "spring_lower": [0, 600, 170],
            "spring_upper": [0, 560, 600],
        },
    },
}
CORNER = "FL"
TRAVEL = 0.08                      # +- m
QUANTITIES = ("camber", "toe", "contact_x", "contact_y", "spring_length")
CLOSURE_PARAMS = ("travel", "rack")     # the parameters that enter the rig-mode closure equations


# ================================================================================ baseline
class HandWrittenCorner:
    """Double-wishbone rig kinematics in plain NumPy, as written without camber (left corner).

    q = (t_x, t_y, t_z, r_x, r_y, r_z): knuckle translation of the wheel centre and rotation
    R = Rz Ry Rx; p = (travel, rack, bounce, roll, pitch, yaw) (the last four unused in the rig).
    """

    LINKS = (("upper_front", "upper_outer"), ("upper_rear", "upper_outer"),
             ("lower_front", "lower_outer"), ("lower_rear", "lower_outer"),
             ("tie_rod_inner", "tie_rod_outer"))

    def __init__(self, table: dict):
        hp = {k: np.array(v, dtype=float) * 1e-3 for k, v in table["hardpoints"].items()}
        self.hp = hp
        self.W0 = hp["wheel_centre"]
        self.radius = table["wheel_radius"] * 1e-3
        self.L = [np.linalg.norm(hp[o] - hp[i]) for i, o in self.LINKS]
        self.outer0 = [hp[o] - self.W0 for _, o in self.LINKS]          # knuckle points rel. W0
        # design spin axis (left wheel: camber top-out positive, toe-in positive)
        a = -math.radians(table.get("camber_deg", 0.0))
        d = -math.radians(table.get("toe_deg", 0.0))
        self.s0 = np.array([-math.sin(d) * math.cos(a), math.cos(d) * math.cos(a), math.sin(a)])
        # lower arm: rotation axis through the two body pivots; spring_lower rides on it
        self.P1 = hp["lower_front"]
        axis = hp["lower_rear"] - hp["lower_front"]
        self.axis = axis / np.linalg.norm(axis)
        o0 = hp["lower_outer"] - self.P1
        self.perp0 = o0 - o0.dot(self.axis) * self.axis
        self.lower_outer0 = hp["lower_outer"] - self.W0
        self.spring_lower0 = hp["spring_lower"] - self.P1
        self.spring_upper = hp["spring_upper"]

    @staticmethod
    def rotation(rx, ry, rz):
        cx, sx, cy, sy, cz, sz = math.cos(rx), math.sin(rx), math.cos(ry), math.sin(ry), math.cos(rz), math.sin(rz)
        Rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
        Ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
        Rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
        return Rz @ Ry @ Rx

    def residual(self, q, p):
        t, R = q[:3], self.rotation(*q[3:])
        centre = self.W0 + t
        r = np.empty(6)
        for k, (inner, _) in enumerate(self.LINKS):
            X_in = self.hp[inner] + (np.array([0.0, p[1], 0.0]) if inner == "tie_rod_inner" else 0.0)
            r[k] = np.linalg.norm(centre + R @ self.outer0[k] - X_in) - self.L[k]
        r[5] = t[2] - p[0]
        return r

    def solve(self, p, q0):
        # MINPACK's forward-difference step and xtol are relative to |x|; at the design position
        # q is 0 up to rounding (1e-16), which makes the step ~1e-24 and hybrd stalls.  So solve
        # for z = q + 1 (unit-scaled unknowns) instead.
        z, info, ier, msg = fsolve(lambda z: self.residual(z - 1.0, p), q0 + 1.0, xtol=1e-12, full_output=True)
        # ier 5 ("not making good progress") at this xtol often means converged to rounding
        if ier != 1 and not np.max(np.abs(info["fvec"])) < 1e-13:
            raise RuntimeError(f"fsolve failed at p = {p}: {msg}")
        return z - 1.0

    def outputs(self, q, p):
        t, R = q[:3], self.rotation(*q[3:])
        s = R @ self.s0
        camber = -math.asin(s[2])
        toe = -math.atan2(-s[0], s[1])
        # ground normal in body axes, k = Rb^T e_z with Rb = Rz(yaw) Ry(pitch) Rx(roll): the body's
        # attitude tilts the ground under the wheel, which moves the contact point (body axes)
        k = self.rotation(p[3], p[4], p[5])[2]
        n = k - k.dot(s) * s
        C = self.W0 + t - self.radius * n / np.linalg.norm(n)
        # spring_lower turns with the lower arm about its pivot axis (Rodrigues)
        o1 = self.W0 + t + R @ self.lower_outer0 - self.P1
        perp1 = o1 - o1.dot(self.axis) * self.axis
        beta = math.atan2(self.axis.dot(np.cross(self.perp0, perp1)), self.perp0.dot(perp1))
        v, e = self.spring_lower0, self.axis
        X_lo = self.P1 + v * math.cos(beta) + np.cross(e, v) * math.sin(beta) + e * e.dot(v) * (1 - math.cos(beta))
        spring = np.linalg.norm(X_lo - self.spring_upper)
        return np.array([camber, toe, C[0], C[1], spring])


def baseline_sweep(corner: HandWrittenCorner, P: np.ndarray, h: float, resolve: bool):
    """Pose, outputs and central-difference derivatives (all six parameters) at every column of P.

    ``resolve=False`` (structured): re-solve at p +- h for travel and rack only; the body modes
    do not enter the closure equations, so their differences are taken at the fixed pose.
    ``resolve=True`` (generic): re-solve at p +- h for every parameter.
    """
    n = P.shape[1]
    Q = np.empty((6, n))
    H = np.empty((len(QUANTITIES), n))
    D = np.zeros((n, len(QUANTITIES), len(POSE_PARAMETERS)))
    q = np.zeros(6)
    for i in range(n):
        p = P[:, i]
        q = corner.solve(p, q)                              # warm start: previous point
        Q[:, i] = q
        H[:, i] = corner.outputs(q, p)
        for j, name in enumerate(POSE_PARAMETERS):
            dp = np.zeros(6)
            dp[j] = h
            if resolve or name in CLOSURE_PARAMS:
                f_plus = corner.outputs(corner.solve(p + dp, q), p + dp)
                f_minus = corner.outputs(corner.solve(p - dp, q), p - dp)
            else:
                f_plus, f_minus = corner.outputs(q, p + dp), corner.outputs(q, p - dp)
            D[i, :, j] = (f_plus - f_minus) / (2 * h)
    return Q, H, D


# ================================================================================== camber
def camber_sweep(cc: CompiledCorner, P: np.ndarray):
    Q = cc.solve("rig", P)
    out = cc.outputs(Q, P)
    _, dh = cc.derivatives("rig", Q, P)
    H = np.array([out[k] for k in QUANTITIES])
    D = np.stack([dh[k] for k in QUANTITIES], axis=1)       # (N, 5, 6)
    return Q, H, D


def compare(Hc, Dc, Hb, Db):
    """Agreement of camber (c) and the baseline (b): outputs and every derivative column."""
    out = {"max_abs_camber_diff": float(np.max(np.abs(Hc[0] - Hb[0]))),
           "max_abs_output_diff": {k: float(np.max(np.abs(Hc[i] - Hb[i]))) for i, k in enumerate(QUANTITIES)}}
    rel, zero = {}, 0.0
    for i, k in enumerate(QUANTITIES):
        for j, m in enumerate(POSE_PARAMETERS):
            scale = np.max(np.abs(Db[:, i, j]))
            diff = np.max(np.abs(Dc[:, i, j] - Db[:, i, j]))
            if scale > 1e-9:
                rel[(k, m)] = float(diff / scale)
            else:                       # a derivative that is 0 along the whole sweep
                zero = max(zero, float(diff))
    out["rel"] = rel
    out["max_rel_derivative_diff"] = max(rel.values())
    out["zero_column_max_abs_diff"] = zero
    return out


def run_case(n, kc, build_s, hand, args, log):
    row = {"n": n}
    t0 = time.perf_counter()
    cc = CompiledCorner(kc)                                  # fresh: no cached CasADi functions
    row["compile_s"] = time.perf_counter() - t0
    P = cc.params(travel=np.linspace(-TRAVEL, TRAVEL, n))
    log(f"  N = {n}: camber ...")
    t0 = time.perf_counter()
    camber_sweep(cc, P)
    row["first_s"] = time.perf_counter() - t0
    times = []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        Qc, Hc, Dc = camber_sweep(cc, P)
        times.append(time.perf_counter() - t0)
    row["camber_s"] = statistics.median(times)
    # the parts of one warm sweep
    t0 = time.perf_counter()
    Q = cc.solve("rig", P)
    row["solve_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    cc.outputs(Q, P)
    row["outputs_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    cc.derivatives("rig", Q, P)
    row["derivatives_s"] = time.perf_counter() - t0
    row["cold_s"] = build_s + row["compile_s"] + row["first_s"]
    row["design_camber_gain"] = float(Dc[n // 2, 0, 0])
    row["design_contact_x_pitch"] = float(Dc[n // 2, 2, POSE_PARAMETERS.index("pitch")])

    variants = [("structured", False)] + ([] if args.no_full else [("full", True)])
    for tag, resolve in variants:
        log(f"  N = {n}: baseline fsolve + central differences ({tag}) ...")
        baseline_sweep(hand, P[:, :5], args.fd_step, resolve)             # warm-up (excluded)
        t0 = time.perf_counter()
        Qb, Hb, Db = baseline_sweep(hand, P, args.fd_step, resolve)
        b = {"baseline_s": time.perf_counter() - t0,
             "solves": n * (1 + 2 * (len(POSE_PARAMETERS) if resolve else len(CLOSURE_PARAMS))),
             "max_abs_pose_diff": float(np.max(np.abs(Qc - Qb)))}
        b.update(compare(Hc, Dc, Hb, Db))
        b["ratio"] = b["baseline_s"] / row["camber_s"]
        b["ratio_cold"] = b["baseline_s"] / row["cold_s"]
        row[tag] = b
    return row


def print_case(r, build_s, args):
    def line(label, wall, per_point="", speedup=""):
        print(f"  {label:<62}{wall:>10}{per_point:>13}{speedup:>10}")

    n = r["n"]
    print()
    print(f"N = {n} points, travel -{TRAVEL * 1e3:g}..+{TRAVEL * 1e3:g} mm (rig mode); at design "
          f"d camber/d travel = {r['design_camber_gain']:.5f} rad/m, d contact_x/d pitch = "
          f"{r['design_contact_x_pitch']:.3f} m/rad")
    line("", "wall [s]", "us / point", "camber x")
    line("camber build: KinematicCorner (SymPy, once per process)", f"{build_s:.3f}")
    line("camber compile: CompiledCorner (SymPy -> CasADi)", f"{r['compile_s']:.3f}")
    line("camber first call (rootfinder, mapaccum, derivative fns)", f"{r['first_s']:.3f}")
    line(f"camber warm: solve + outputs + derivatives (median of {args.repeats})", f"{r['camber_s']:.4f}",
         f"{r['camber_s'] / n * 1e6:.1f}", "1.0")
    line("  part: solve (Newton, mapaccum continuation)", f"{r['solve_s']:.4f}")
    line("  part: outputs", f"{r['outputs_s']:.4f}")
    line("  part: derivatives (implicit function, 6 parameters)", f"{r['derivatives_s']:.4f}")
    line("camber cold: build + compile + first call", f"{r['cold_s']:.3f}", f"{r['cold_s'] / n * 1e6:.0f}")
    labels = {"structured": "re-solve: travel, rack", "full": "re-solve: all 6"}
    for tag in ("structured", "full"):
        if tag in r:
            b = r[tag]
            line(f"baseline fsolve + FD ({labels[tag]}; {b['solves']} solves)", f"{b['baseline_s']:.3f}",
                 f"{b['baseline_s'] / n * 1e6:.0f}", f"{b['ratio']:.0f}")
            line("  ... against camber cold", "", "", f"{b['ratio_cold']:.1f}")
    b = r["structured"]
    print(f"  agreement (structured baseline): max |pose diff| {b['max_abs_pose_diff']:.1e} (m, rad); "
          f"max |output diff| " + ", ".join(f"{k} {v:.1e}" for k, v in b["max_abs_output_diff"].items()))
    print(f"  derivatives: max |d_camber - d_fd| / max |d_fd| along the sweep (FD step {args.fd_step:g}; "
          f"'0' = the derivative is 0 on the whole sweep):")
    print(f"    {'':<16}" + "".join(f"{m:>10}" for m in POSE_PARAMETERS))
    for k in QUANTITIES:
        print(f"    {'d' + k:<16}" + "".join(f"{b['rel'][(k, m)]:>10.1e}" if (k, m) in b["rel"] else f"{'0':>10}"
                                          for m in POSE_PARAMETERS))
    print(f"    zero columns: max |d_camber - d_fd| {b['zero_column_max_abs_diff']:.1e}")
    if "full" in r:
        f = r["full"]
        print(f"  full-FD baseline: max |camber diff| {f['max_abs_camber_diff']:.1e} rad, max rel derivative "
              f"diff {f['max_rel_derivative_diff']:.1e}, zero columns {f['zero_column_max_abs_diff']:.1e}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--points", type=int, nargs="+", default=[201, 2001], help="sweep sizes (default 201 2001)")
    ap.add_argument("--repeats", type=int, default=5, help="warm camber repeats (median)")
    ap.add_argument("--fd-step", type=float, default=1e-5, help="central-difference step (m, rad) for the baseline")
    ap.add_argument("--no-full", action="store_true", help="skip the re-solve-for-all-6 baseline variant")
    args = ap.parse_args(argv)
    log = lambda s: print(s, file=sys.stderr, flush=True)  # noqa: E731

    start = time.perf_counter()
    rows = []
    try:
        geometry = geometry_from_dict(GEOMETRY, name="bench")
        corner = next(c for c in geometry.corners if c.label == CORNER)
        t0 = time.perf_counter()
        kc = KinematicCorner(corner, geometry.cg)
        build_s = time.perf_counter() - t0
        hand = HandWrittenCorner(GEOMETRY["front"])
        for n in args.points:
            rows.append(run_case(n, kc, build_s, hand, args, log))
    finally:
        if _OWN_CACHE:
            shutil.rmtree(_OWN_CACHE, ignore_errors=True)

    print("bench_kinematics: double-wishbone parallel-travel sweep, pose + derivatives of camber, toe, "
          "contact x/y, spring length w.r.t. (travel, rack, bounce, roll, pitch, yaw); camber "
          "CompiledCorner vs hand-written NumPy + scipy fsolve + central differences")
    for r in rows:
        print_case(r, build_s, args)
    print(f"\ntotal benchmark wall time {time.perf_counter() - start:.1f} s")

    head = max(rows, key=lambda r: r["n"])
    hs = head["structured"]
    checks = [r[t] for r in rows for t in ("structured", "full") if t in r]
    out = {"benchmark": "kinematics", "camber_s": round(head["camber_s"], 5),
           "baseline_s": round(hs["baseline_s"], 3), "ratio": round(hs["ratio"], 1),
           "ratio_cold": round(hs["ratio_cold"], 2), "points": head["n"],
           "build_s": round(build_s, 3), "compile_s": round(head["compile_s"], 3),
           "first_call_s": round(head["first_s"], 3),
           "max_abs_camber_diff": float(f"{max(c['max_abs_camber_diff'] for c in checks):.3g}"),
           "max_rel_derivative_diff": float(f"{max(c['max_rel_derivative_diff'] for c in checks):.3g}"),
           "fd_step": args.fd_step}
    if "full" in head:
        out.update({"baseline_full_s": round(head["full"]["baseline_s"], 3),
                    "ratio_full": round(head["full"]["ratio"], 1)})
    for r in rows:
        n = r["n"]
        out.update({f"n{n}_camber_s": round(r["camber_s"], 5),
                    f"n{n}_baseline_s": round(r["structured"]["baseline_s"], 3),
                    f"n{n}_ratio": round(r["structured"]["ratio"], 1),
                    f"n{n}_ratio_cold": round(r["structured"]["ratio_cold"], 2),
                    f"n{n}_first_call_s": round(r["first_s"], 3)})
        if "full" in r:
            out[f"n{n}_ratio_full"] = round(r["full"]["ratio"], 1)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
