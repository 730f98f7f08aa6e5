#!/usr/bin/env python
"""Benchmark: camber's minimum-time ISO 3888-1 lane change against the same NLP written in rockit.

The work (issue 13's benchmark): the minimum-time double lane change of
:mod:`camber.ocp.problems.lane_change` on the single-track model with Magic Formula axle tyres
(``camber.compiled('single_track', tyre_model='axle')``, the default ``.tir``, no wheel spin),
80 km/h entry, direct multiple shooting with N intervals of ``substeps`` RK4 steps, IPOPT with an
exact Hessian, MUMPS, the default tolerance (1e-8) and ``mu_strategy = adaptive``.

* camber: :func:`camber.ocp.problems.lane_change.lane_change_problem` (the driver model's run as
  the initial guess) with the model parameters folded in as numbers (``fold_parameters=True``) and
  ``derivatives='native'``: the constraint Jacobian and Lagrangian Hessian assembled from one
  interval's and one node's exact derivatives, compiled to C and mapped over the grid on the
  machine's cores (:mod:`camber.ocp.synthesis.derivatives`); ``ocp.build()`` (construction,
  including the C compile: the benchmark's cache is private, so it is always cold) and
  ``ocp.solve()`` (the solver call).  The same problem is also timed with those derivatives in
  CasADi's VM (``'structured'``) and with CasADi's own derivatives of the whole NLP (``'casadi'``,
  what camber did before): the native-vs-VM measurement.
* baseline: rockit (``rockit-meco``) with the *same* NLP content, written the way rockit writes
  it: the compiled model's CasADi ``rhs(x, u, p)`` Function as ``set_der``; ``MultipleShooting(N,
  M=substeps, intg='rk')``; the same cone, exit, entry, bound and rate constraints, built from the
  same helpers (``corner_expressions``, ``section_indicator``) with the same widening and margin;
  the same variable scales; the same initial guess (camber's, decoded from its NLP start point);
  the same IPOPT options dict (``expand`` included), and CasADi's own derivatives (rockit's).

Piecewise-linear controls in both.  camber's controls are linear between the nodes; rockit's are
piecewise constant.  In rockit each controlled input is therefore a *state* u with u' = v, v the
piecewise-constant control (rockit's own ``control(order=1)`` construction, a first-order hold).
RK4 on the augmented system evaluates the model at u(t_a), u(t_a + h/2) (twice) and u(t_a + h),
exactly the linear interpolation camber's interval function feeds the same RK4, so the two
discretised dynamics are the same function of (x_k, u_k, u_k+1, T); camber's rate constraint
(u_k+1 - u_k) / h in [-r, r] is rockit's bound on v_k, and the control bounds at the N+1 nodes
are path constraints on the state u.  The two NLPs thus have the same feasible set and optimum;
they differ in layout only (rockit has N v-variables and N u-continuity equations more, keeps the
bounds on u and the fixed entry states as general constraints, and T unscaled, camber T / T_guess),
so IPOPT's path and iteration counts differ while the objectives agree to IPOPT's tolerance.

Reported: construction time (camber: the NLP build, after the shared problem setup and driver
guess; rockit: posing, then transcription + solver creation, i.e. its first ``solve()`` minus the
median of the later ones), solve time (the wall time of the solver call: camber's ``nlpsol`` call,
rockit's ``solve()`` once transcribed; median of ``--repeats`` solves from the same start, rockit
solving once more first), iterations, objective.  Also the same problem on
Maalej's Model A (``maalej_a``, MF 6.1, 24 states), camber only, one solve with an IPOPT wall-time
limit, on request (``--model-a``).  Its wheel-spin modes are stiff: multiple shooting needs 21 RK4
substeps per interval at N = 50 (one interval's Hessian is then 50 million instructions, and the
NLP expanded to SX exceeded 24 GB), so Model A runs on Radau collocation (degree 3, implicit, one
model evaluation per collocation point) with structured derivatives in the VM (its per-interval
functions exceed the native-code limit); the replay integrates the inputs with the stable RK4 substeps.  Ends with one line of JSON: ``ratio`` = rockit solve time / camber solve time.

Usage::

    python benchmarks/bench_ocp.py [--N 50] [--repeats 3] [--no-constant] [--model-a] [--model-a-limit 600]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import tempfile
import time

if "CAMBER_CACHE_DIR" not in os.environ:            # house rule: a private cache, removed at the end
    _TMP_CACHE = tempfile.mkdtemp(prefix="camber-bench-ocp-")
    os.environ["CAMBER_CACHE_DIR"] = _TMP_CACHE
else:
    _TMP_CACHE = None

import casadi as ca  # noqa: E402
import numpy as np  # noqa: E402

#: IPOPT options of both sides, over camber's problem defaults (mu_strategy adaptive, print_level 0)
IPOPT = {"ipopt.hessian_approximation": "exact", "ipopt.linear_solver": "mumps", "ipopt.tol": 1e-8}


def camber_problem(cm, N: int, substeps: int | None, extra: dict | None = None, expand: bool = True,
                   fold: bool = True, derivatives: str = "native", transcription: str = "multiple-shooting"):
    """The lane change posed by camber; returns (problem, setup seconds)."""
    from camber.ocp.problems.lane_change import LaneChangeSettings, lane_change_problem

    s = time.perf_counter()
    prob = lane_change_problem(cm, LaneChangeSettings(N=N, substeps=substeps, cone_margin=cone_margin_for(N),
                                                      solver_options={**IPOPT, **(extra or {})}, expand=expand,
                                                      derivatives=derivatives, transcription=transcription))
    prob.ocp.fold_parameters = fold          # the model parameters as numbers in the NLP (before any build)
    return prob, time.perf_counter() - s


def cone_margin_for(N: int) -> float:
    """The corners' clearance at the nodes [m]: a_y h^2 / 8 between nodes (lane_change's docstring:
    3 mm at N = 100, 18 mm at N = 40), so 1 cm at N >= 80, 2 cm below."""
    return 0.01 if N >= 80 else 0.02


def camber_solve(prob):
    """One camber solve from the problem's start: (solution, wall seconds of the nlpsol call)."""
    sol = prob.ocp.solve()
    return sol, float(sol.stats["solve_time"])


def rockit_problem(prob, constant_parameters: bool = False):
    """The same NLP in rockit (module docstring).  Returns (ocp, handles).

    ``constant_parameters``: the model parameters as numbers in the graph (CasADi folds them into
    the expanded SX) instead of NLP parameters as camber passes them (so that changing one does
    not rebuild the NLP)."""
    import rockit

    from camber.ocp.problems.lane_change import corner_expressions, section_indicator

    ocp_c, s, g = prob.ocp, prob.settings, prob.geometry
    tr = ocp_c.build()
    ctx = tr.ctx
    model, N, M = ocp_c.model, ctx.N, s.substeps
    nx, nc = ctx.nx, ctx.nc
    controls = list(ctx.controls)
    # camber's start point, decoded from its (scaled) NLP vector
    w0, _, _ = tr.initial_guess(ocp_c)
    Xg = w0[ctx.Xi] * ctx.sx[:, None]
    Ug = w0[ctx.Ui] * ctx.su[:, None]
    T0 = float(w0[0] * ctx.T_scale)
    Vg = np.diff(Ug, axis=1) / (T0 / N)

    ratio = abs(g["steer_ratio"])
    steer_lim, steer_rate = s.steer_limit * ratio, s.steer_rate_limit * ratio
    rate_of = {n: (steer_rate if n in g["steer"] else s.torque_rate_limit) for n in controls}

    ro = rockit.Ocp(T=rockit.FreeTime(T0))
    x = ro.state(nx, scale=ca.DM(ctx.sx))
    uc = ro.state(nc, scale=ca.DM(ctx.su))                       # the controlled inputs: a first-order hold
    v = ro.control(nc, scale=ca.DM([rate_of[n] for n in controls]))
    u_full = ca.vertcat(*[uc[controls.index(n)] if n in controls else 0.0 for n in model.input_names])
    if constant_parameters:
        p = ca.DM(ocp_c.p_value)
    else:
        p = ro.parameter(model.n_params)
        ro.set_value(p, np.asarray(ocp_c.p_value, float))
    ro.set_der(x, model.rhs(x, u_full, p))
    ro.set_der(uc, v)

    iY = model.state_names.index(g["Y"])
    for i in range(nx):                                          # entry: straight running, Y free
        if i != iY:
            ro.subject_to(ro.at_t0(x[i]) == float(prob.x0[i]))
    for j, n in enumerate(controls):
        if n in g["steer"]:
            ro.subject_to(-steer_lim <= (uc[j] <= steer_lim))
        else:
            ro.subject_to(uc[j] >= 0)
        ro.subject_to(-rate_of[n] <= (v[j] <= rate_of[n]), include_last=False)
    for names, limit in ((g["drive"], s.drive_torque_limit), (g["brake"], s.brake_torque_limit)):
        if names:
            ro.subject_to(sum(uc[controls.index(n)] for n in names) <= limit)
    X, Y, psi = (x[model.state_names.index(g[k])] for k in ("X", "Y", "psi"))
    corners = corner_expressions(X, Y, psi, g["front"], g["rear"], s.vehicle_width)
    x_end = prob.sections[-1].x_end
    for k in (2, 3):                                             # the rear corners past the last exit line
        ro.subject_to(ro.at_tf(corners[k][0]) >= x_end)
    d = g["widening"]
    for sec in prob.sections:                                    # the cones (lane_change's docstring)
        if not sec.gated:
            continue
        lo, hi = sec.right + s.cone_margin, sec.left - s.cone_margin
        for cx, cy in corners:
            ind = section_indicator(cx, sec.x_start, sec.x_end, d)
            ro.subject_to(ind * (cy - hi) <= 0)
            ro.subject_to(ind * (lo - cy) <= 0)
    ro.add_objective(ro.T)
    ro.method(rockit.MultipleShooting(N=N, M=M, intg="rk"))
    # the very same IPOPT options (expand too), without camber's own derivative functions
    ro.solver("ipopt", {k: v for k, v in tr.options.items() if k not in ("jac_g", "hess_lag")})
    ro.set_initial(x, Xg)
    ro.set_initial(uc, Ug)
    ro.set_initial(v, Vg)
    return ro, {"x": x, "uc": uc, "v": v, "T0": T0}


def rockit_solve(ro):
    """One rockit ``solve()``: (solution, wall seconds of the call)."""
    s = time.perf_counter()
    sol = ro.solve()
    return sol, time.perf_counter() - s


def evaluation_times(stats: dict) -> dict:
    """Wall seconds [s] IPOPT spent in each NLP function (CasADi's ``t_wall_nlp_*`` statistics);
    the rest of the solver call is IPOPT itself (mostly the MUMPS factorisations)."""
    return {k[len("t_wall_nlp_"):]: float(v) for k, v in stats.items() if k.startswith("t_wall_nlp_") and v}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--N", type=int, default=50, help="multiple-shooting intervals (the problem's default is 100)")
    ap.add_argument("--substeps", type=int, default=None, help="RK4 steps per interval (default camber's choice)")
    ap.add_argument("--repeats", type=int, default=3, help="solves per side for the median")
    ap.add_argument("--no-constant", action="store_true",
                    help="skip the rockit variant with the model parameters folded in as constants")
    ap.add_argument("--model-a", action="store_true",
                    help="also run Maalej's Model A (24 states, 21 RK4 substeps at N = 50; expanded to SX it needs "
                         "more than 24 GB, so it is built without expand: slow, not part of the default run)")
    ap.add_argument("--variants", nargs="*", default=["structured", "casadi"],
                    help="camber's derivatives in CasADi's VM to time as well (structured, casadi)")
    ap.add_argument("--model-a-limit", type=float, default=600.0, help="IPOPT wall-time limit [s] of Model A")
    args = ap.parse_args()

    import camber

    try:
        t = time.perf_counter()
        cm, hit = camber.compiled("single_track", tyre_model="axle")
        print(f"single_track (MF axle tyres): {'from the cache' if hit else 'derived and compiled'} in "
              f"{time.perf_counter() - t:.1f} s; states {', '.join(cm.state_names)}")
        prob, t_setup = camber_problem(cm, args.N, args.substeps)
        t = time.perf_counter()
        tr = prob.ocp.build()
        t_build_c = time.perf_counter() - t
        print(f"problem setup (track, driver guess): {t_setup:.2f} s; N = {args.N}, {prob.settings.substeps} RK4 "
              f"substeps, controls {', '.join(prob.ocp.controls)}; camber NLP {tr.nw} variables, {tr.ng} constraints")

        walls_c, sol_c = [], None
        for _ in range(args.repeats):
            sol_c, w = camber_solve(prob)
            walls_c.append(w)
        st_c = sol_c.stats
        J_c = float(st_c["objective"])
        sd = tr.derivatives
        print(f"camber derivatives: {prob.settings.derivatives}; blocks {', '.join(sd.structured)}; native "
              f"{len(sd.native)} functions, compiled in {sd.compile_time:.1f} s (of the {t_build_c:.1f} s build)")

        # the same camber problem with the derivatives in CasADi's VM: structured, and CasADi's own
        variants = {}
        for kind in args.variants:
            pv, _ = camber_problem(cm, args.N, args.substeps, derivatives=kind)
            t = time.perf_counter()
            trv = pv.ocp.build()
            tb = time.perf_counter() - t
            wv, sv = [], None
            for _ in range(args.repeats):
                sv, w = camber_solve(pv)
                wv.append(w)
            variants[kind] = {"build": tb, "solve": statistics.median(wv), "iterations": int(sv.stats["iterations"]),
                              "J": float(sv.stats["objective"]), "eval": evaluation_times(trv.solver.stats())}

        def rockit_run(constant):
            t = time.perf_counter()
            ro, h = rockit_problem(prob, constant)
            t_pose = time.perf_counter() - t
            # the first solve() also transcribes and creates the solver (expand, derivatives): construction
            sol, first = rockit_solve(ro)
            walls = []
            for _ in range(max(args.repeats, 1)):
                sol, w = rockit_solve(ro)
                walls.append(w)
            X = np.array(sol.sample(h["x"], grid="control")[1], float).reshape(args.N + 1, -1)
            return {"sol": sol, "stats": sol.stats, "walls": walls, "J": float(sol.value(ro.T)),
                    "iterations": int(sol.stats["iter_count"]), "build": t_pose + first - statistics.median(walls),
                    "dx": float(np.max(np.abs(X - sol_c.X.T)))}

        rk = rockit_run(False)
        sol_r, st_r, walls_r, J_r, it_r, t_build_r, dx = (rk[k] for k in ("sol", "stats", "walls", "J", "iterations",
                                                                        "build", "dx"))
        rkc = rockit_run(True) if not args.no_constant else None
        t_c, t_r = statistics.median(walls_c), statistics.median(walls_r)
        ev_c, ev_r = evaluation_times(tr.solver.stats()), evaluation_times(st_r)
        rel = abs(J_r - J_c) / abs(J_c)
        print()
        print(f"{'':<34}{'construct [s]':>14}{'solve [s]':>11}{'iterations':>12}{'objective T [s]':>18}  status")
        print(f"{'camber (lane_change_problem)':<34}{t_build_c:>14.2f}{t_c:>11.2f}{st_c['iterations']:>12d}"
              f"{J_c:>18.10f}  {st_c['status']}")
        print(f"{'rockit (same NLP, first-order hold)':<34}{t_build_r:>14.2f}{t_r:>11.2f}{it_r:>12d}"
              f"{J_r:>18.10f}  {st_r['return_status']}")
        if rkc is not None:
            print(f"{'rockit, parameters folded in':<34}{rkc['build']:>14.2f}{statistics.median(rkc['walls']):>11.2f}"
                  f"{rkc['iterations']:>12d}{rkc['J']:>18.10f}  {rkc['stats']['return_status']}")
        for kind, v in variants.items():
            print(f"{'camber, ' + kind + ' (VM)':<34}{v['build']:>14.2f}{v['solve']:>11.2f}{v['iterations']:>12d}"
                  f"{v['J']:>18.10f}")
        print(f"solve times: camber {', '.join(f'{w:.2f}' for w in walls_c)}; rockit {', '.join(f'{w:.2f}' for w in walls_r)} s"
              f" (solver call wall time, median of {args.repeats})")
        print(f"objective relative difference {rel:.2e} (goal <= 1e-6); largest state difference of the optima "
              f"{dx:.2e}; ratio rockit / camber = {t_r / t_c:.2f} (goal >= 3)")

        ev_k = evaluation_times(rkc["stats"]) if rkc is not None else {}
        print("function evaluations in the last solve [s] (camber / rockit / rockit folded): " + "; ".join(
            f"{k} {ev_c.get(k, 0.0):.3f} / {ev_r.get(k, 0.0):.3f} / {ev_k.get(k, 0.0):.3f}"
            for k in sorted(set(ev_c) | set(ev_r)) if max(ev_c.get(k, 0.0), ev_r.get(k, 0.0)) >= 1e-3))
        out = {"benchmark": "ocp_lane_change", "model": "single_track", "tyre_model": "axle", "N": args.N,
               "substeps": prob.settings.substeps, "camber_s": round(t_c, 3), "baseline_s": round(t_r, 3),
               "ratio": round(t_r / t_c, 2), "camber_iterations": int(st_c["iterations"]), "rockit_iterations": it_r,
               "camber_objective": J_c, "rockit_objective": J_r, "objective_rel_diff": rel,
               "camber_build_s": round(t_build_c, 2), "rockit_build_s": round(t_build_r, 2),
               "max_state_difference": dx}
        for kind, v in variants.items():
            out.update({f"camber_{kind}_s": round(v["solve"], 3), f"camber_{kind}_iterations": v["iterations"],
                        f"camber_{kind}_build_s": round(v["build"], 2),
                        f"native_speedup_vs_{kind}": round(v["solve"] / t_c, 2)})
            print(f"function evaluations [s], native / {kind}: " + "; ".join(
                f"{k} {ev_c.get(k, 0.0):.3f} / {v['eval'].get(k, 0.0):.3f}" for k in ("g", "jac_g", "hess_l")))
        if rkc is not None:
            out.update({"rockit_folded_s": round(statistics.median(rkc["walls"]), 3),
                        "rockit_folded_iterations": rkc["iterations"], "rockit_folded_objective": rkc["J"],
                        "ratio_folded": round(statistics.median(rkc["walls"]) / t_c, 2)})

        if args.model_a:
            from camber.ocp.synthesis import SolveFailed

            t = time.perf_counter()
            cma, hit = camber.compiled("maalej_a")
            print(f"\nmaalej_a: {'from the cache' if hit else 'derived and compiled'} in {time.perf_counter() - t:.1f} s")
            # Radau collocation: implicit, so the stiff wheel-spin modes need no RK4 substeps in the NLP
            pa, t_setup_a = camber_problem(cma, args.N, None, {"ipopt.max_wall_time": args.model_a_limit},
                                          derivatives="structured", transcription="radau")
            t = time.perf_counter()
            tra = pa.ocp.build()
            t_build_a = time.perf_counter() - t
            rep_a, worst_a = float("nan"), ""
            try:
                out_a = pa.solve()
                st_a = out_a.solution.stats
                rep_a = out_a.replay_error
                diffs = {n: float(np.max(np.abs(out_a.replay[n][::pa.settings.substeps] - out_a.solution.states[n])))
                         for n in cma.state_names}
                worst_a = max(diffs, key=diffs.get)
                passed_a = out_a.passed
            except SolveFailed as exc:
                st_a = exc.last.stats                       # e.g. the wall-time limit: the last iterate
                passed_a = False
            print(f"maalej_a: setup {t_setup_a:.1f} s (driver guess {pa.guess.time:.3f} s), Radau collocation N = "
                  f"{args.N} degree 3, NLP {tra.nw} variables, {tra.ng} constraints; build {t_build_a:.1f} s, solve "
                  f"{st_a['solve_time']:.1f} s, {st_a['iterations']} iterations, T = {st_a['objective']:.6f} s "
                  f"({st_a['status']}); replay ({pa.settings.substeps} RK4 steps per interval) differs by "
                  f"{rep_a:.3g} at most (in {worst_a or '-'}), every cone cleared on the replay: {passed_a}")
            out.update({"model_a_s": round(float(st_a["solve_time"]), 2), "model_a_iterations": int(st_a["iterations"]),
                        "model_a_objective": float(st_a["objective"]), "model_a_status": st_a["status"],
                        "model_a_build_s": round(t_build_a, 2), "model_a_driver_time": pa.guess.time,
                        "model_a_replay_error": rep_a, "model_a_replay_worst_state": worst_a,
                        "model_a_passed": bool(passed_a)})
        print(json.dumps(out))
    finally:
        if _TMP_CACHE is not None:
            shutil.rmtree(_TMP_CACHE, ignore_errors=True)


if __name__ == "__main__":
    main()
