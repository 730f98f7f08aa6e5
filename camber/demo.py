"""``camber demo``: the main job on bundled defaults, written up in ``DIR/report.md``.

For now (issue 2): derive the quarter car both ways and check they agree, compile it (cached),
read its natural frequencies and static deflections off the linearisation, simulate a bump and
an ISO 8608 random road, and run the half car over the same bump; tyres, fitting, C export and
suspension kinematics follow (issues 3-9), and Maalej's full-vehicle Models A and B in braking
and a lane change (issue 11), and the standard handling tests ISO 3888-1 and FMVSS 126 on Model A
(issue 12), and a minimum-time lane change by optimal control (issue 13).  Every figure and number goes into the report.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Callable

import numpy as np

from camber.codegen.files import atomic_write
from camber.codegen.simulate import simulate
from camber.maneuvers import maneuver_inputs
from camber.models import compiled, model

__all__ = ["run_demo"]

FILES = ["report.md", "quarter_car_equations.tex", "quarter_car_bump.png", "quarter_car_random_road.png",
         "quarter_car_bump.csv", "half_car_bump.png", "tyres", "fit", "export", "kinematics", "vehicle", "handling", "optimal", "study"]
DEMO_TIR = "mf61_example.tir"
DEMO_CLASSIC = "pacejka87_fy"
DEMO_GEOMETRY = "sedan"


def _reraise_interrupt() -> None:
    """A Ctrl-C that reached us as another exception (CasADi wraps one raised in a Python callback
    into a RuntimeError) stops the demo instead of being reported as an unavailable section."""
    from camber.outputs import INTERRUPTED

    if INTERRUPTED.is_set():
        raise KeyboardInterrupt


def _modes(A: np.ndarray) -> list[tuple[float, float, float]]:
    """(modal frequency |lambda|/2pi [Hz], damped frequency Im/2pi [Hz], damping ratio) of each
    oscillatory mode of A, lowest first."""
    ev = np.linalg.eigvals(A)
    ev = ev[ev.imag > 1e-9]
    return sorted((abs(l) / (2 * np.pi), l.imag / (2 * np.pi), -l.real / abs(l)) for l in ev)


def _save_plot(result, path: Path, names, title: str, force: bool) -> None:
    fig = result.plot(names, title=title)   # a Figure, no pyplot: the caller's backend is untouched
    with atomic_write(path, "wb", force=force) as fh:
        fig.savefig(fh, format="png", dpi=100)


def _tyre_section(out: Path, force: bool) -> list[str]:
    """Curves of a bundled .tir file and of a classic model, and their key numbers."""
    from camber.tyre_plots import plot_tyre
    from camber.tyres import tyre

    lines = ["## 5. Tyres", ""]
    mf = tyre(DEMO_TIR)
    t0 = time.perf_counter()
    plot_tyre(mf, out / "tyres" / "mf61", force=force, title=DEMO_TIR)
    Fz0 = mf.model.parameters["FNOMIN"].value
    k = mf.forces(Fz0, 0.0, 0.0, outputs=("Kxk", "Kya", "Kyg0", "Re", "muy", "mux"))
    a = np.radians(np.linspace(-15, 15, 601))
    fy = mf.forces(Fz0, 0.0, a)["Fy"]
    lines += [f"**{DEMO_TIR}** (Magic Formula {'.'.join(mf.model.options['version'][2:])}, TYRESIDE "
              f"{mf.model.options['tyreside']}), at FNOMIN = {Fz0:.0f} N: cornering stiffness "
              f"{k['Kya'] / 1e3:.1f} kN/rad, slip stiffness {k['Kxk'] / 1e3:.1f} kN, camber stiffness "
              f"{k['Kyg0'] / 1e3:.2f} kN/rad, peak |Fy| {np.abs(fy).max():.0f} N (mu_y {float(k['muy']):.3f}), "
              f"effective rolling radius {float(k['Re']) * 1e3:.1f} mm. Plots drawn in {time.perf_counter() - t0:.2f} s.", ""]
    for name in ("tyre_fy_alpha.png", "tyre_fx_kappa.png", "tyre_mz_alpha.png", "tyre_combined.png"):
        lines += [f"![{name}](tyres/mf61/{name})", ""]
    try:
        classic = tyre(DEMO_CLASSIC)
    except Exception as exc:  # pragma: no cover - reported, not hidden
        _reraise_interrupt()
        return lines + ["", f"(classic model '{DEMO_CLASSIC}' unavailable: {exc})", ""]
    lbf, deg = 4.4482216152605, np.pi / 180
    rows = ["", f"**{DEMO_CLASSIC}** (Maalej 1988, Table 3.3 constants, Fy in lb at alpha in deg; the digest's "
            "recomputed table values in brackets):", "",
            "| Fz [lb] | 1 deg | 4 deg | 8 deg | 15 deg |", "|---|---|---|---|---|"]
    expected = {462: (-114, -374, -471, -509), 995: (-210, -636, -819, -908), 1455: (-227, -807, -1116, -1256)}
    for Fz_lb, ref in expected.items():
        fy = classic.forces(Fz_lb * lbf, 0.0, np.array([1, 4, 8, 15]) * deg)["Fy"] / lbf
        rows.append(f"| {Fz_lb} | " + " | ".join(f"{v:.0f} [{r}]" for v, r in zip(fy, ref)) + " |")
    plot_tyre(classic, out / "tyres" / DEMO_CLASSIC, force=force, title=f"{DEMO_CLASSIC} (Maalej 1988)")
    return lines + rows + ["", f"![{DEMO_CLASSIC}](tyres/{DEMO_CLASSIC}/tyre_fy_alpha.png)", ""]


def _fit_section(out: Path, force: bool, progress, final: Path | None = None) -> list[str]:
    """MF 6.1 fitted to synthetic data from a bundled .tir (perturbed start), with its report; and
    the classic models fitted to the 1988 Appendix A data."""
    from camber.fitting import fit
    from camber.io.tir import read_tir
    from camber.io.tyre_data import synthetic_data
    from camber.tyres import _resolve

    lines = ["## 6. Fitting", ""]
    data = synthetic_data(DEMO_TIR, mode="all", noise=0.01, seed=0)
    truth = read_tir(_resolve(DEMO_TIR)).values_si()
    perturbed = ("PCX1", "PDX1", "PKX1", "PCY1", "PDY1", "PKY1", "PKY2", "PEY1", "QBZ1", "QDZ1", "RBX1", "RBY1")
    start_tir = out / "fit" / "start_perturbed.tir"
    start_tir.parent.mkdir(parents=True, exist_ok=True)
    tir = read_tir(_resolve(DEMO_TIR))
    for k in perturbed:
        tir.set(k, 1.2 * truth[k])
    tir.write(start_tir, force=True)
    t0 = time.perf_counter()
    from camber.fit_report import write_report

    result = fit(data, "mf61", "all", start=start_tir, out=out / "fit" / "mf61_fitted.tir",
                 force=True, progress=lambda line: progress("   " + line.strip()))
    # the report names the fitted file where it will be, not in the temporary directory
    write_report(result, data, out / "fit" / "mf61", force=True,
                 written=(final if final is not None else out) / "fit" / "mf61_fitted.tir")
    t_fit = time.perf_counter() - t0
    noise = {c: 0.01 * float(np.max(np.abs(data.outputs[c]))) for c in data.outputs}
    lines += [f"{len(data)} points generated from `{DEMO_TIR}` (pure lateral, pure longitudinal and combined sweeps at "
              f"3 loads x 3 cambers) with 1 % noise; start: the same file with {len(perturbed)} coefficients x 1.2. "
              f"Fitted in MF-Tool order in {t_fit:.1f} s (report included); written to `fit/mf61_fitted.tir` before "
              f"the report `fit/mf61/report.md` was drawn.", "", result.table(), "",
              "Noise standard deviations: " + ", ".join(f"{c} {v:.3g}" for c, v in noise.items()) +
              " (the fit's RMSE should sit at these).", "",
              "| coefficient | truth | start | fitted | 95 % CI (+/-) |", "|---|---|---|---|---|"]
    for k in perturbed:
        for st in result.stages:
            if k in st.values:
                lines.append(f"| {k} | {truth[k]:.5g} | {st.start[k]:.5g} | {st.values[k]:.5g} | {st.ci[k]:.2g} |")
                break
    lines += ["", "![fy0 fit](fit/mf61/fit_fy0.png)", ""]
    try:
        lines += _classic_fit_lines(out, force)
    except Exception as exc:  # pragma: no cover - reported in the report, not hidden
        _reraise_interrupt()
        lines += [f"(classic fits unavailable: {exc})", ""]
    return lines


def _classic_fit_lines(out: Path, force: bool) -> list[str]:
    """Pacejka 1987 and the polynomial fitted to the 1988 lateral data (zero longitudinal slip)."""
    from camber.fitting import fit
    from camber.io.tyre_data import maalej1988_data

    data = maalej1988_data()["fy_vs_slip"]
    lbf = 4.4482216152605
    rows = ["Maalej (1988) Appendix A lateral force at zero longitudinal slip (one load, 800 lbf, 5 slip "
            "angles), fitted with the classic models (parameter sets written to `fit/*.toml`):", "",
            "| model | RMSE [lbf] | start RMSE [lbf] | coefficients fitted | time [s] |", "|---|---|---|---|---|"]
    for family in ("pacejka87", "polynomial"):
        t0 = time.perf_counter()
        r = fit(data, family, out=out / "fit" / f"maalej1988_{family}.toml", force=True)
        st = r.stages[0]
        start = f"{st.rmse_start / lbf:.1f}" if np.isfinite(st.rmse_start) else "-"
        rows.append(f"| {family} | {st.rmse / lbf:.1f} | {start} | {len(st.fitted)} | {time.perf_counter() - t0:.2f} |")
    return rows + ["", "The full model comparison (accuracy and time per model, against Maalej's Table 3.4) is in "
                   "`docs/fitting.md`.", ""]


def _export_section(out: Path, force: bool, cm) -> list[str]:
    """Export the quarter car as C, build it with make, run the example, compare with camber."""
    import shutil
    import subprocess

    from camber.codegen.export import export_c

    lines = ["## 7. C export", ""]
    if shutil.which("make") is None or shutil.which("cc") is None and shutil.which("gcc") is None:
        return lines + ["(skipped: no make or C compiler on this machine)", ""]
    inputs, T = maneuver_inputs(cm, "bump", 10.0)
    t = np.linspace(0.0, T, int(T / 1e-3) + 1)
    U = np.vstack([np.asarray(inputs[n](t), float) if n in inputs else np.zeros(t.size) for n in cm.input_names])
    folder = out / "export" / "quarter_car"
    t0 = time.perf_counter()
    files = export_c(cm, folder, inputs=U, t=t, force=True)
    t_gen = time.perf_counter() - t0
    t0 = time.perf_counter()
    build = subprocess.run(["make", "-s", "-C", str(folder)], capture_output=True, text=True)
    t_build = time.perf_counter() - t0
    if build.returncode != 0:
        return lines + [f"(build failed: {build.stderr.strip()[-300:]})", ""]
    t0 = time.perf_counter()
    run = subprocess.run(["./quarter_car_sim", "maneuver_inputs.csv"], cwd=folder, capture_output=True, text=True)
    t_run = time.perf_counter() - t0
    X = np.loadtxt(run.stdout.splitlines()[1:], delimiter=",")
    ref = simulate(cm, t, dict(zip(cm.input_names, U)))
    err = max(float(np.max(np.abs(X[:, 1 + i] - ref[s]))) for i, s in enumerate(cm.state_names))
    size = sum(f.stat().st_size for f in files) / 1024
    return lines + [f"`camber export quarter_car` wrote {len(files)} files ({size:.0f} KiB: CasADi-generated C, a "
                    "documented header with index constants and default parameters, `main.c`, `Makefile`, "
                    f"`CMakeLists.txt`) in {t_gen:.2f} s; `make` built them in {t_build:.2f} s with no CasADi; the "
                    f"native example simulated the bump ({t.size - 1} RK4 steps) in {t_run * 1e3:.0f} ms including "
                    f"process start and CSV output. Largest difference from `camber.simulate` on every state: "
                    f"{err:.1e}.", ""]


def _fmt(value: float, digits: int = 3) -> str:
    return "-" if value is None or not np.isfinite(value) else f"{value:.{digits}f}"


def _kinematics_section(out: Path, force: bool) -> list[str]:
    """Parallel and opposite travel of the bundled sedan, its derivative table, Maalej's 2-D check."""
    from camber.kinematics import (KinematicSuspension, opposite_travel, parallel_travel, suspension_derivatives,
                                   write_derivative_table)
    from camber.kinematics_plots import plot_curves

    kin = out / "kinematics"
    kin.mkdir(exist_ok=True)
    t0 = time.perf_counter()
    sus = KinematicSuspension(DEMO_GEOMETRY)
    g = sus.geometry
    lines = ["## 8. Suspension kinematics", "",
             f"Bundled geometry `{DEMO_GEOMETRY}.toml`: {g.source}. Front {g.axles['front'].kind.description}; rear "
             f"{g.axles['rear'].kind.description}. Track {g.track('front') * 1e3:.0f} / {g.track('rear') * 1e3:.0f} mm, "
             f"wheelbase {g.wheelbase * 1e3:.0f} mm. ISO 8855 axes; camber top-out positive, toe-in positive.", ""]
    rows = [("camber gain [deg/10 mm]", "camber_gain", 180 / np.pi / 100),
            ("bump steer (toe) [deg/10 mm]", "bump_steer", 180 / np.pi / 100),
            ("caster [deg]", "caster", 180 / np.pi), ("kingpin inclination [deg]", "kpi", 180 / np.pi),
            ("scrub radius [mm]", "scrub_radius", 1e3), ("mechanical trail [mm]", "trail", 1e3),
            ("spring motion ratio [-]", "spring_motion_ratio", 1.0), ("wheel rate [N/mm]", "wheel_rate", 1e-3),
            ("anti-dive / anti-lift (braking) [%]", ("anti_dive", "anti_lift_braking"), 100.0),
            ("anti-squat / anti-lift (traction) [%]", ("anti_squat", "anti_lift_traction"), 100.0)]
    curves = {}
    figures = []
    for axle in ("front", "rear"):
        c = parallel_travel(sus, axle)
        curves[axle] = c
        c.to_csv(kin / f"parallel-travel_{axle}.csv", force=force)
        figures += plot_curves(c, kin, force=force)
    table = ["| design value (left wheel) | front | rear |", "|---|---|---|"]
    for label, key, k in rows:
        cells = []
        for axle, wheel in (("front", "FL"), ("rear", "RL")):
            keys = key if isinstance(key, tuple) else (key,)
            v = next((curves[axle].summary.get(f"{kk}_{wheel}") for kk in keys
                      if f"{kk}_{wheel}" in curves[axle].summary), None)
            cells.append(_fmt(None if v is None else v * k, 2))
        table.append(f"| {label} | {cells[0]} | {cells[1]} |")
    table.append(f"| roll-centre height [mm] | {_fmt(curves['front'].summary['roll_centre_height'] * 1e3, 1)} | "
                 f"{_fmt(curves['rear'].summary['roll_centre_height'] * 1e3, 1)} |")
    f = curves["front"]
    cam, _ = f.display("camber_FL")
    tr, _ = f.display("travel_FL")
    lines += ["Parallel wheel travel, +-80 mm (body fixed, both wheels together):", ""] + table + [
        "", f"Front camber goes from {cam[0]:+.2f} deg at {tr[0]:.0f} mm to {cam[-1]:+.2f} deg at {tr[-1]:+.0f} mm; "
        f"front track changes by {np.ptp(f.display('track_change')[0]):.1f} mm over the travel.", ""]
    lines += [f"![{p.stem}](kinematics/{p.name})" for p in figures if "camber" in p.stem or "roll_centre" in p.stem] + [""]

    o = opposite_travel(sus, "front")
    o.to_csv(kin / "opposite-travel_front.csv", force=force)
    ofig = plot_curves(o, kin, force=force)
    roll = o["roll_angle"]
    i0 = o.design_index
    outer = np.gradient(o["camber_ground_FR"], roll)[i0]      # left turn: body rolls right (roll > 0), FR is outside
    rc_y, _ = o.display("roll_centre_y")
    lines += ["Opposite wheel travel (roll) of the front axle: with the body rolling towards the outer (right) wheel, "
              f"that wheel's camber to the ground changes by {outer:+.3f} deg per deg of roll (the suspension recovers "
              f"{100 * (1 - abs(outer)):.0f} % of the body's lean); the roll centre moves {np.ptp(rc_y):.0f} mm sideways "
              f"over {np.degrees(np.ptp(roll)):.1f} deg of roll.", ""]
    lines += [f"![{p.stem}](kinematics/{p.name})" for p in ofig if "camber" in p.stem] + [""]

    table_d = suspension_derivatives(sus)
    write_derivative_table(table_d, kin / "suspension_derivatives.csv", force=force)
    write_derivative_table(table_d, kin / "suspension_derivatives_sae_in.csv", force=force, axes="SAE",
                           length_unit="in")
    lines += ["Suspension derivatives at design (Maalej's Tables 6.1/6.2 form; SI, ISO axes; camber and steer are "
              "rotations about +x and +z). Contact points stay on the ground while the body moves about the CG:", "",
              "| derivative | unit | " + " | ".join(table_d.wheels) + " |", "|---|---|" + "---|" * len(table_d.wheels)]
    for name, unit, vals in table_d.rows():
        lines.append(f"| {name} | {unit or '-'} | " + " | ".join(f"{vals[w]:.5g}" for w in table_d.wheels) + " |")
    cg = g.cg
    from camber.symbolic.kinematics.closure import design_contact_point
    yaw_err = max(abs(table_d.get("x", "yaw", c.label) + (design_contact_point(c)[1] - cg[1])) for c in g.corners)
    lines += ["", f"Check: the yaw column equals (-y, x, 1, 0) of each contact point relative to the CG to "
              f"{yaw_err:.1e} m/rad (a rigid rotation of the whole corner). Files: `kinematics/suspension_derivatives.csv`, "
              "`kinematics/suspension_derivatives_sae_in.csv` (SAE axes, inches, as in the thesis).", ""]

    # Maalej's own 2-D example: our general solver against his closed form (Eq. 3.28, 3.35, 3.40)
    from camber.symbolic.kinematics import maalej
    two_d = KinematicSuspension("maalej_2d")
    t2 = suspension_derivatives(two_d)
    pts = two_d.geometry.axles["front"].left.points
    inch = 0.0254
    from camber.symbolic.kinematics.closure import design_contact_point
    corner = two_d.geometry.axles["front"].left
    cg2 = two_d.geometry.require_cg("the 2-D check")
    yz = {k: ((v[1] - cg2[1]) / inch, (v[2] - cg2[2]) / inch) for k, v in pts.items()}
    c = design_contact_point(corner)
    yz["contact"] = ((c[1] - cg2[1]) / inch, (c[2] - cg2[2]) / inch)
    lines += ["Maalej's 2-D SLA test geometry (digest §5.8, `maalej_2d.toml`): camber's implicit-function "
              "derivatives of the general closure against Maalej's closed forms (Eqs. 3.28, 3.35, 3.40):", "",
              "| derivative | camber (general solver) | Maalej closed form | digest §5.8 |", "|---|---|---|---|"]
    closed = _maalej_2d(maalej, yz)
    worst, same_sign = 0.0, True
    for name, (q, m, scale), key, digest in (
            ("dy/dbounce [in/in]", ("y", "bounce", 1.0), "dy_dz", -0.051042),
            ("dy/droll [in/rad]", ("y", "roll", 1 / inch), "dy_droll", 18.621875),
            ("dcamber/dbounce [rad/in]", ("camber", "bounce", inch), "dcamber_dz", 0.002083),
            ("dcamber/droll [-]", ("camber", "roll", 1.0), "dcamber_droll", 1.056250),
            ("dspring/dbounce [in/in]", ("spring", "bounce", 1.0), "dL_dz", 0.592387),
            ("dspring/droll [in/rad]", ("spring", "roll", 1 / inch), "dL_droll", 15.994448)):
        ours = t2.get(q, m, "FL") * scale
        ref = closed[key]
        worst = max(worst, abs(ours - ref))
        same_sign &= np.sign(ours) == np.sign(ref) == np.sign(digest)
        lines.append(f"| {name} | {ours:+.6f} | {ref:+.6f} | {digest:+.6f} |")
    lines += ["", f"The general solver and the closed forms agree to {worst:.1e}"
              + (", signs included (the digest's numbers are z-up with y outboard: ISO axes for a left wheel)."
                 if same_sign else "; some signs differ (see `camber/data/geometry/README.md`)."), ""]
    lines += [f"Kinematics section: {time.perf_counter() - t0:.1f} s (symbolic closure, CasADi Newton sweeps, "
              "implicit-function derivatives).", ""]
    return lines


def _maalej_2d(maalej, yz: dict) -> dict:
    """Maalej's closed-form 2-D derivatives (Eqs. 3.28, 3.35, 3.40) for the planar geometry (inches, CG origin)."""
    A, B = yz["upper_inner"], yz["upper_outer"]
    D, C = yz["lower_inner"], yz["lower_outer"]
    O, E, F = yz["contact"], yz["spring_lower"], yz["spring_upper"]
    values = dict(maalej.sla_2d_vectorial(A, B, C, D, O))
    values.update(maalej.sla_2d_spring(A, B, C, D, O, E, F))
    return {k: float(v) for k, v in values.items() if not hasattr(v, "shape")}


# ------------------------------------------------------------------------------------------------
# 9. full vehicle: Maalej's Model A (14 DOF) and Model B (kinematic suspension)
# ------------------------------------------------------------------------------------------------

#: the full-vehicle section's models (bound by role: no signal name of theirs appears below)
VEHICLE_MODELS = ("maalej_a", "maalej_b")
#: Maalej's straight-braking speed, 48 mph [m/s] (Maalej 1988 §6.5)
VEHICLE_BRAKING_SPEED = 48 * 0.44704
#: lane-change speed [m/s] (80 km/h, the issue's lane change)
VEHICLE_LANE_SPEED = 80 / 3.6
#: simulated time per manoeuvre [s]: braking from 0.5 s (ramp 0.2 s), lane-change steer 0.5-2.5 s
VEHICLE_DURATION = {"braking": 3.5, "lane-change": 5.0}
#: sample interval of the stored trajectories [s]; the integrator substeps inside it
VEHICLE_SAMPLE = 0.01
#: fraction of the largest stable RK4 step actually used
VEHICLE_STEP_MARGIN = 0.8
#: the deceleration is fitted from this long after the brake ramp ends [s] (pitch settled)
VEHICLE_SETTLE = 0.3


def _signal(result, cm, kind: str, role: str, **where) -> np.ndarray:
    """The time series of the one state or output with ``role`` (and wheel/axle) of ``cm``."""
    return result[cm.find(kind, role, **where)]


def _state_or_output(result, cm, role: str) -> np.ndarray:
    kind = "state" if cm.interface.has("state", role) else "output"
    return _signal(result, cm, kind, role)


def _vehicle_runs(progress) -> dict:
    """Compile Models A and B (cached), pick each one's RK4 step from its stability limit and run
    braking from 48 mph and the lane change at 80 km/h.  Returns per model its compiled model,
    timings, steps and the two simulation results."""
    from camber.codegen.integrators import stability
    from camber.maneuvers import initial_state

    runs = {}
    for name in VEHICLE_MODELS:
        t0 = time.perf_counter()
        cm, hit = compiled(name)
        t_compile = time.perf_counter() - t0
        x_fast = initial_state(cm, VEHICLE_BRAKING_SPEED)
        rep = stability(cm, x_fast)
        # the slip modes stiffen as the car slows: take the limit at the slowest speed reached too
        rep_slow = stability(cm, speed=0.4 * VEHICLE_BRAKING_SPEED)
        h_stable = min(rep.step("rk4"), rep_slow.step("rk4"))
        substeps = max(1, int(np.ceil(VEHICLE_SAMPLE / (VEHICLE_STEP_MARGIN * h_stable))))
        h = VEHICLE_SAMPLE / substeps
        sims, walls = {}, {}
        for man, speed in (("braking", VEHICLE_BRAKING_SPEED), ("lane-change", VEHICLE_LANE_SPEED)):
            inputs, T = maneuver_inputs(cm, man, speed, VEHICLE_DURATION[man])
            x0 = x_fast if man == "braking" else initial_state(cm, speed)
            t = np.linspace(0.0, T, int(round(T / VEHICLE_SAMPLE)) + 1)
            t1 = time.perf_counter()
            sims[man] = simulate(cm, t, inputs, x0=x0, method="rk4", substeps=substeps)
            walls[man] = time.perf_counter() - t1
        runs[name] = dict(cm=cm, hit=hit, t_compile=t_compile, h_stable=rep.step("rk4"), h_slow=rep_slow.step("rk4"),
                          limit=rep.describe("rk4"), h=h, substeps=substeps, sims=sims, walls=walls)
        progress(f"   {name}: {'cached' if hit else 'derived and compiled'} in {t_compile:.1f} s; RK4 step "
                 f"{h * 1e3:.2f} ms; braking {walls['braking']:.2f} s, lane change {walls['lane-change']:.2f} s")
    return runs


def _braking_numbers(cm, r) -> dict:
    """Deceleration (fit of the forward speed after the ramp), pitch, load transfer of one braking run."""
    from camber.maneuvers import BRAKING

    t = r.t
    U = _signal(r, cm, "state", "longitudinal_speed")
    fit = t >= BRAKING["start"] + BRAKING["ramp"] + VEHICLE_SETTLE
    decel = -float(np.polyfit(t[fit], U[fit], 1)[0])
    loads = {w: _signal(r, cm, "output", "normal_load", wheel=w) for w in ("FL", "FR", "RL", "RR")}
    front = loads["FL"] + loads["FR"]
    total = sum(loads.values())
    q = _signal(r, cm, "state", "pitch_rate")
    theta = _signal(r, cm, "state", "pitch_angle")
    kappa = np.array([_signal(r, cm, "output", "slip_ratio", wheel=w) for w in ("FL", "FR", "RL", "RR")])
    return dict(decel=decel, U0=float(U[0]), U1=float(U[-1]),
                distance=float(_signal(r, cm, "state", "position_x")[-1]),
                theta=float(np.degrees(theta[fit].mean())), q_peak=float(np.degrees(np.abs(q).max())),
                transfer=float(front[fit].mean() - front[0]), total0=float(total[0]),
                total_end=float(total[fit].mean()), kappa_min=float(kappa[:, fit].min()))


def _lane_numbers(cm, r) -> dict:
    """Final heading, lateral offset, peak yaw rate and lateral acceleration of one lane change."""
    psi = _signal(r, cm, "state", "heading")
    r_ = _signal(r, cm, "state", "yaw_rate")
    Y = _signal(r, cm, "state", "position_y")
    ay = _signal(r, cm, "output", "lateral_acceleration")
    alpha = np.array([_signal(r, cm, "output", "slip_angle", wheel=w) for w in ("FL", "FR", "RL", "RR")])
    return dict(psi_end=float(np.degrees(psi[-1])), psi_peak=float(np.degrees(np.abs(psi).max())),
                Y_end=float(Y[-1]), r_peak=float(np.degrees(np.abs(r_).max())),
                ay_peak=float(np.abs(ay).max()), alpha_peak=float(np.degrees(np.abs(alpha).max())))


def _max_difference(r_a, cm_a, r_b, cm_b, role: str) -> tuple[float, float]:
    """Largest |A - B| of the state with ``role`` over the common time grid, and A's peak |value|."""
    a, b = _signal(r_a, cm_a, "state", role), _signal(r_b, cm_b, "state", role)
    return float(np.max(np.abs(a - b))), float(np.max(np.abs(a)))


_STYLE = {"maalej_a": dict(ls="-", label="A"), "maalej_b": dict(ls="--", label="B")}
_WHEEL_COLOURS = {"FL": "C0", "FR": "C1", "RL": "C2", "RR": "C3"}


def _vehicle_figures(runs: dict, folder: Path, force: bool) -> list[str]:
    """The four overlay figures (A solid, B dashed): trajectory, speeds, slips, normal loads."""
    from camber.plot_style import new_figure, save_png, style

    folder.mkdir(parents=True, exist_ok=True)
    mans = (("braking", "braking from 48 mph"), ("lane-change", "lane change at 80 km/h"))
    deg = 180 / np.pi
    written = []

    def done(fig, name):
        save_png(fig, folder / name, force=force)
        written.append(name)

    with style():
        fig = new_figure(2, 1)
        axes = fig.subplots(1, 2, squeeze=False)[0]
        for ax, (man, title) in zip(axes, mans):
            for name, run in runs.items():
                cm, r = run["cm"], run["sims"][man]
                ax.plot(_signal(r, cm, "state", "position_x"), _signal(r, cm, "state", "position_y"),
                        color="k", **_STYLE[name])
            ax.set_xlabel("X [m]")
            ax.set_ylabel("Y [m]")
            ax.set_title(title)
            ax.legend()
        fig.suptitle("Trajectory of the centre of mass (earth axes, Y left), Maalej Models A and B")
        done(fig, "trajectory.png")

        fig = new_figure(2, 3, height=8.0)
        axes = fig.subplots(3, 2, sharex="col", squeeze=False)
        rows = (("longitudinal_speed", "forward speed U [m/s]", 1.0), ("pitch_rate", "pitch rate q [deg/s]", deg),
                ("yaw_rate", "yaw rate r [deg/s]", deg))
        for j, (man, title) in enumerate(mans):
            for i, (role, label, k) in enumerate(rows):
                ax = axes[i, j]
                for name, run in runs.items():
                    cm, r = run["cm"], run["sims"][man]
                    ax.plot(r.t, k * _signal(r, cm, "state", role), color="k", **_STYLE[name])
                ax.set_ylabel(label)
                ax.legend()
            axes[0, j].set_title(title)
            axes[-1, j].set_xlabel("time [s]")
        fig.suptitle("Speeds: Maalej Model A (solid) and Model B (dashed)")
        done(fig, "speeds.png")

        fig = new_figure(2, 2, height=7.0)
        axes = fig.subplots(2, 2, sharex="col", squeeze=False)
        rows = (("slip_ratio", "slip ratio kappa [-]", 1.0), ("slip_angle", "slip angle alpha [deg]", deg))
        for j, (man, title) in enumerate(mans):
            for i, (role, label, k) in enumerate(rows):
                ax = axes[i, j]
                for name, run in runs.items():
                    cm, r = run["cm"], run["sims"][man]
                    for w, c in _WHEEL_COLOURS.items():
                        ax.plot(r.t, k * _signal(r, cm, "output", role, wheel=w), color=c,
                                ls=_STYLE[name]["ls"], label=f"{_STYLE[name]['label']} {w}")
                ax.set_ylabel(label)
                ax.legend(ncol=2)
            axes[0, j].set_title(title)
            axes[-1, j].set_xlabel("time [s]")
        fig.suptitle("Tyre slips (ISO-W) per wheel: Model A solid, Model B dashed")
        done(fig, "slips.png")

        fig = new_figure(2, 1)
        axes = fig.subplots(1, 2, squeeze=False)[0]
        for ax, (man, title) in zip(axes, mans):
            for name, run in runs.items():
                cm, r = run["cm"], run["sims"][man]
                for w, c in _WHEEL_COLOURS.items():
                    ax.plot(r.t, _signal(r, cm, "output", "normal_load", wheel=w) / 1e3, color=c,
                            ls=_STYLE[name]["ls"], label=f"{_STYLE[name]['label']} {w}")
            ax.set_xlabel("time [s]")
            ax.set_ylabel("normal load Fz [kN]")
            ax.set_title(title)
            ax.legend(ncol=2)
        fig.suptitle("Normal loads per wheel: Model A solid, Model B dashed")
        done(fig, "loads.png")
    return written


def _vehicle_section(out: Path, force: bool, progress) -> list[str]:
    """Maalej's Models A and B on the same vehicle (Brookwood) in braking and a lane change."""
    from camber.maneuvers import BRAKING, LANE_CHANGE

    from camber.symbolic.vehicles import MODELS

    t_section = time.perf_counter()
    lines = ["## 9. Full vehicle: Maalej's Models A and B", ""]
    missing = [n for n in VEHICLE_MODELS if n not in MODELS]
    if missing:  # pragma: no cover - reported in the report, not hidden
        return lines + [f"(skipped: model(s) {', '.join(missing)} not available)", ""]
    runs = _vehicle_runs(progress)
    a, b = (runs[n] for n in VEHICLE_MODELS)
    figures = _vehicle_figures(runs, out / "vehicle", force)
    for name, run in runs.items():
        for man, r in run["sims"].items():
            r.to_csv(out / "vehicle" / f"{name}_{man}.csv", force=force)
    brake = {n: _braking_numbers(run["cm"], run["sims"]["braking"]) for n, run in runs.items()}
    lane = {n: _lane_numbers(run["cm"], run["sims"]["lane-change"]) for n, run in runs.items()}
    dU, _ = _max_difference(a["sims"]["braking"], a["cm"], b["sims"]["braking"], b["cm"], "longitudinal_speed")
    dq, q_peak = _max_difference(a["sims"]["braking"], a["cm"], b["sims"]["braking"], b["cm"], "pitch_rate")
    dr, r_peak = _max_difference(a["sims"]["lane-change"], a["cm"], b["sims"]["lane-change"], b["cm"], "yaw_rate")
    dUl, _ = _max_difference(a["sims"]["lane-change"], a["cm"], b["sims"]["lane-change"], b["cm"], "longitudinal_speed")
    target = BRAKING["deceleration"]
    lines += [
        "Maalej (1988) compares his 14-DOF lumped Model A (body, four unsprung masses on their suspension "
        "springs, four wheel spins) with Model B (the body on kinematic suspension: wheel positions, camber and "
        "steer follow the body through the suspension derivatives of Table 6.2; no unsprung degrees of freedom) "
        "on the 1971 Chevrolet Brookwood of Fig. 6.17, in straight braking from 48 mph and a lane change. Both "
        "models here use their default tyres and are bound by role only (speeds, slips and loads found by role, "
        "the manoeuvres' brake torques and handwheel steer likewise).", "",
        "| model | states | RHS instructions | compiled | largest stable RK4 step at 48 mph / 19 mph [ms] | step used [ms] "
        "| wall time per simulated second, braking / lane change [s/s] |",
        "|---|---|---|---|---|---|---|"]
    for name, run in runs.items():
        cm = run["cm"]
        lines.append(f"| {name} | {cm.n_states} | {cm.info.get('rhs_instructions')} | "
                     f"{'from cache' if run['hit'] else 'derived'} in {run['t_compile']:.1f} s | "
                     f"{run['h_stable'] * 1e3:.2f} / {run['h_slow'] * 1e3:.2f} | {run['h'] * 1e3:.3f} | "
                     f"{run['walls']['braking'] / VEHICLE_DURATION['braking']:.3f} / "
                     f"{run['walls']['lane-change'] / VEHICLE_DURATION['lane-change']:.3f} |")
    ratio = b["h_stable"] / a["h_stable"]
    lines += ["", f"Model B's largest stable RK4 step is {ratio:.1f} x Model A's (Maalej's T7, his Sec. 6.4: 0.02 s "
              f"against 0.009 s): A's fastest modes are the wheel hop and tyre modes, which B does not have "
              f"(A's limit: {a['limit']}; B's: {b['limit']}). Each model runs at "
              f"{VEHICLE_STEP_MARGIN:g} x its own limit (taken at the slower of 48 mph and 0.4 x 48 mph, where the "
              f"slip modes are stiffer), in substeps of the {VEHICLE_SAMPLE * 1e3:.0f} ms sample interval; the wall "
              "times are the whole `simulate` calls (CasADi VM, integrator set-up included).", ""]
    lines += [f"**Braking from 48 mph** ({VEHICLE_BRAKING_SPEED:.2f} m/s; brake torques ramped in "
              f"{BRAKING['ramp']:g} s from {BRAKING['start']:g} s to 0.4 g of each wheel's static load, "
              f"{VEHICLE_DURATION['braking']:g} s simulated):", "",
              "| quantity | Model A | Model B |", "|---|---|---|",
              f"| deceleration after the ramp [m/s^2] (target {target:.3f}) | {brake['maalej_a']['decel']:.3f} | "
              f"{brake['maalej_b']['decel']:.3f} |",
              f"| forward speed at {VEHICLE_DURATION['braking']:g} s [m/s] | {brake['maalej_a']['U1']:.3f} | "
              f"{brake['maalej_b']['U1']:.3f} |",
              f"| distance travelled [m] | {brake['maalej_a']['distance']:.2f} | {brake['maalej_b']['distance']:.2f} |",
              f"| pitch angle while braking [deg] (+ nose down) | {brake['maalej_a']['theta']:.3f} | "
              f"{brake['maalej_b']['theta']:.3f} |",
              f"| peak pitch rate [deg/s] | {brake['maalej_a']['q_peak']:.3f} | {brake['maalej_b']['q_peak']:.3f} |",
              f"| load transferred to the front axle [N] | {brake['maalej_a']['transfer']:.0f} | "
              f"{brake['maalej_b']['transfer']:.0f} |",
              f"| sum of normal loads at rest / while braking [N] | {brake['maalej_a']['total0']:.0f} / "
              f"{brake['maalej_a']['total_end']:.0f} | {brake['maalej_b']['total0']:.0f} / "
              f"{brake['maalej_b']['total_end']:.0f} |",
              f"| most negative slip ratio [-] | {brake['maalej_a']['kappa_min']:.4f} | {brake['maalej_b']['kappa_min']:.4f} |",
              "", f"A against B (T15: the two agree in forward speed and pitch velocity): largest forward-speed "
              f"difference {dU:.3f} m/s, largest pitch-rate difference {np.degrees(dq):.3f} deg/s "
              f"({100 * dq / q_peak:.0f} % of A's peak pitch rate).", ""]
    lines += [f"**Lane change at 80 km/h** (one period of a {LANE_CHANGE['frequency']:g} Hz sine of "
              f"{LANE_CHANGE['amplitude']:g} rad road-wheel steer, applied as handwheel angle, from "
              f"{LANE_CHANGE['start']:g} s; {VEHICLE_DURATION['lane-change']:g} s simulated):", "",
              "| quantity | Model A | Model B |", "|---|---|---|",
              f"| lateral offset at the end [m] (+ left) | {lane['maalej_a']['Y_end']:.3f} | {lane['maalej_b']['Y_end']:.3f} |",
              f"| heading at the end / its peak [deg] | {lane['maalej_a']['psi_end']:.3f} / {lane['maalej_a']['psi_peak']:.3f} | "
              f"{lane['maalej_b']['psi_end']:.3f} / {lane['maalej_b']['psi_peak']:.3f} |",
              f"| peak yaw rate [deg/s] | {lane['maalej_a']['r_peak']:.3f} | {lane['maalej_b']['r_peak']:.3f} |",
              f"| peak lateral acceleration [m/s^2] | {lane['maalej_a']['ay_peak']:.3f} | {lane['maalej_b']['ay_peak']:.3f} |",
              f"| peak slip angle [deg] | {lane['maalej_a']['alpha_peak']:.3f} | {lane['maalej_b']['alpha_peak']:.3f} |",
              "", f"A against B: largest yaw-rate difference {np.degrees(dr):.3f} deg/s ({100 * dr / r_peak:.0f} % of "
              f"A's peak), largest forward-speed difference {dUl:.4f} m/s.", ""]
    lines += [f"![vehicle {f[:-4]}](vehicle/{f})" for f in figures] + [""]
    lines += [f"Trajectories (every state, input and output every {VEHICLE_SAMPLE * 1e3:.0f} ms): "
              + ", ".join(f"`vehicle/{n}_{m}.csv`" for n in runs for m in ("braking", "lane-change"))
              + f". Full-vehicle section: {time.perf_counter() - t_section:.1f} s.", ""]
    return lines


#: the handling tests of section 10, on Model A: (manoeuvre, options)
HANDLING = (("iso3888-1", {"search": True}), ("sine-with-dwell", {}))


def _handling_remarks(name: str, result) -> list[str]:
    """A sentence on what the numbers mean: the highest passing speed, the first spinning scalar."""
    m = result.metrics
    if name.startswith("iso3888") and isinstance(m.get("highest_passing_speed"), float):
        return [f"At the standard's 80 km/h entry the car {'passes' if result.passed else 'fails'}; the highest "
                f"passing entry speed found by bisection is {m['highest_passing_speed'] * 3.6:.1f} km/h.", ""]
    runs = result.tables.get("runs")
    if name == "sine-with-dwell" and runs:
        bad = [s for s, a, b in zip(runs["scalar"], runs["passed_1_0"], runs["passed_1_75"]) if not (a and b)]
        if bad:
            return [f"The yaw-rate ratios fail from {min(bad):g} A on (the car spins: Model A has no stability "
                    "control), so the run fails the lateral-stability criterion S5.2; the responsiveness criterion "
                    "S5.3 (lateral displacement at 1.07 s) is "
                    f"{'met' if m.get('passed_responsiveness') else 'not met'}.", ""]
        return ["Every run meets the yaw-rate-ratio limits.", ""]
    return []


def _metric_rows(result, limit: int = 14) -> list[str]:
    rows = []
    for k, v in result.metrics.items():
        if isinstance(v, (dict, list)) or len(rows) >= limit:
            continue
        u = result.units.get(k, "")
        text = f"{v:.4g}" if isinstance(v, float) else str(v)
        rows.append(f"| {k} | {text} | {u} |")
    return rows


def _handling_section(out: Path, force: bool, progress) -> list[str]:
    """Standard handling tests on Model A: ISO 3888-1 (closed loop, the driver) and FMVSS 126."""
    from camber.maneuvers import maneuver

    t_section = time.perf_counter()
    cm, _ = compiled("maalej_a")
    lines = ["## 10. Handling tests on Model A", "",
             "Standard tests bound to the model by role: the ISO 3888-1 double lane change driven by camber's "
             "path-following driver (pure pursuit with preview, steer lag and rate limit, PI speed control; "
             "closed inside the compiled simulation) through the standard's cone lane, and the FMVSS 126 sine "
             "with dwell (slowly increasing steer to find the 0.3 g angle, then the sine-with-dwell series).", ""]
    for name, options in HANDLING:
        progress(f"10: {name} on {cm.name}")
        t0 = time.perf_counter()
        m = maneuver(name, **options)
        result = m.run(cm)
        wall = time.perf_counter() - t0
        folder = out / "handling" / name
        result.save(folder, force=force)
        verdict = "" if result.passed is None else f" Verdict: **{'pass' if result.passed else 'fail'}**."
        lines += [f"**{name}** ({m.description}; {m.standard}), {len(result.runs)} simulation(s) in {wall:.1f} s."
                  + verdict, "", "| metric | value | unit |", "|---|---|---|", *_metric_rows(result), ""]
        lines += _handling_remarks(name, result)
        lines += [f"![{stem}](handling/{name}/{stem}.png)" for stem, _ in result.figures] + [""]
        lines += [f"Note: {n}" for n in result.notes] + ([""] if result.notes else [])
    lines += [f"Handling section: {time.perf_counter() - t_section:.1f} s.", ""]
    return lines


#: the minimum-time lane change of section 11: model options and problem options
OPTIMAL = ({"tyre_model": "axle"}, {"N": 60})


def _optimal_section(out: Path, force: bool, progress) -> list[str]:
    """Optimal control: the minimum-time ISO 3888-1 lane change on the single track with MF tyres."""
    from camber.problems import problem

    t0 = time.perf_counter()
    model_options, options = OPTIMAL
    cm, _ = compiled("single_track", **model_options)
    prob = problem("min-time-lane-change", **options)
    result = prob.solve(cm, progress=progress)
    result.save(out / "optimal", force=force)
    m = result.metrics
    lines = ["## 11. Optimal control: minimum-time ISO 3888-1 lane change", "",
             f"The single track with its Magic Formula tyres (Sedan_Pac02Tire.tir per axle) enters the ISO 3888-1 "
             f"cone lane at {prob.speed * 3.6:.0f} km/h; steer and drive/brake torques (bounded and rate-limited) "
             "are chosen to leave the lane as early as possible with the four corners of the vehicle inside "
             f"every gate (multiple shooting, N = {prob.N}, IPOPT with exact derivatives; the initial guess is the "
             "path-following driver's run).", "",
             "| quantity | value |", "|---|---|",
             f"| minimum time through the lane [s] | {m['minimum_time']:.3f} |",
             f"| the driver's time over the same distance [s] | {m['driver_time']:.3f} |",
             f"| peak lateral acceleration [m/s^2] | {m['peak_lateral_acceleration']:.2f} |",
             f"| exit speed [km/h] | {m['exit_speed'] * 3.6:.1f} |",
             f"| IPOPT | {m['status']}, {m['iterations']} iterations, build {m['build_time']:.1f} s, "
             f"solve {m['solve_time']:.1f} s |",
             f"| replay through `simulate`: largest state difference | {m['replay_error']:.1e} |",
             f"| every corner inside every gate on the replay | {'yes' if m['passed'] else 'no'} |", ""]
    lines += [f"![{stem}](optimal/{stem}.png)" for stem, _ in result.figures] + [""]
    lines += [f"Optimal-control section: {time.perf_counter() - t0:.1f} s.", ""]
    return lines


#: the study of section 12 (camber/data/studies/)
DEMO_STUDY = "quarter_car_ride"


def _study_section(out: Path, force: bool, progress) -> list[str]:
    """A small study: spring rate and damping against ride comfort, on a local Dask cluster."""
    import importlib.util
    import tomllib
    from importlib import resources

    from camber.studies import run_study

    t0 = time.perf_counter()
    path = Path(str(resources.files("camber.data").joinpath("studies", f"{DEMO_STUDY}.toml")))
    study = tomllib.loads(path.read_text(encoding="utf-8"))
    dask = importlib.util.find_spec("distributed") is not None
    note = ""
    if not dask:         # the core install: the same study in one process
        study["run"]["backend"] = "local"
        note = (" Dask is not installed here, so the study ran in this process (`pip install 'camber[studies]'` "
                "runs it on a local cluster, as `make demo` does).")
    result = run_study(study, out / "study", quiet=True, force=force)
    m, st = result.metrics, result.stats
    best = int(np.nanargmin(m["weighted_rms_z"]))
    harsh = int(np.nanargmax(m["weighted_rms_z"]))
    k, c = result.cases.values[:, 0], result.cases.values[:, 1]
    corr = {name: np.corrcoef(np.c_[k, c, m[name]].T)[2, :2] for name in ("weighted_rms_z", "dynamic_load_coefficient_FL")}
    where = (f"a local Dask cluster of {st.get('workers')} workers ({st['chunks']} chunks)" if st.get("backend") == "dask"
             else "one process")
    lines = ["## 12. A study: spring rate and damping against ride comfort", "",
             f"The bundled study `{DEMO_STUDY}.toml`: the quarter car over the 80 mm bump at 10 m/s, with k_s and c_s "
             f"drawn by a seeded Latin hypercube ({len(result)} cases, {len(result.errors)} failed), run on {where} "
             f"in {st['seconds']:.1f} s; every case's simulation in one mapped call per chunk "
             f"({st['mapped']} mapped, {st['looped']} looped).{note}", "",
             "| | k_s [N/m] | c_s [N s/m] | weighted RMS body acceleration [m/s^2] | dynamic load coefficient |",
             "|---|---|---|---|---|",
             f"| most comfortable case | {k[best]:.0f} | {c[best]:.0f} | {m['weighted_rms_z'][best]:.3f} | "
             f"{m['dynamic_load_coefficient_FL'][best]:.3f} |",
             f"| harshest case | {k[harsh]:.0f} | {c[harsh]:.0f} | {m['weighted_rms_z'][harsh]:.3f} | "
             f"{m['dynamic_load_coefficient_FL'][harsh]:.3f} |", "",
             ("The most comfortable case is also the kindest to the tyre load (the lowest dynamic load "
              "coefficient)." if int(np.nanargmin(m["dynamic_load_coefficient_FL"])) == best else
              "The kindest case to the tyre load (lowest dynamic load coefficient) is another: k_s "
              f"{k[int(np.nanargmin(m['dynamic_load_coefficient_FL']))]:.0f} N/m, c_s "
              f"{c[int(np.nanargmin(m['dynamic_load_coefficient_FL']))]:.0f} N s/m."), "",
             "Correlation with k_s, c_s: weighted RMS acceleration "
             f"{corr['weighted_rms_z'][0]:+.2f}, {corr['weighted_rms_z'][1]:+.2f}; dynamic load coefficient "
             f"{corr['dynamic_load_coefficient_FL'][0]:+.2f}, {corr['dynamic_load_coefficient_FL'][1]:+.2f}. "
             "The table is `study/summary.csv`; `camber sweep quarter_car_ride --out DIR` runs the same.", "",
             "![tornado](study/tornado.png)", "", "![scatter matrix](study/scatter_matrix.png)", "",
             f"Study section: {time.perf_counter() - t0:.1f} s.", ""]
    return lines


def run_demo(out: Path, force: bool = False, progress: Callable[[str], None] = print) -> Path:
    """Run the demo into directory ``out``; return the path of the report.

    Everything is written into a temporary sibling directory and moved into ``out`` at the end
    (:func:`camber.outputs.output_directory`): an error or Ctrl-C leaves ``out`` as it was, and with
    ``force`` the previous demo's files are replaced only once the new ones are complete.
    """
    from camber.outputs import output_directory

    out = Path(out)
    with output_directory(out, FILES, force) as work:
        _run_demo(work, out, progress)
    report = out / "report.md"
    progress(f"wrote {report}")
    return report


def _run_demo(out: Path, final: Path, progress: Callable[[str], None]) -> None:
    """The demo's work, written into the (temporary) directory ``out``; ``final`` is where it will be."""
    force = True     # ``out`` is fresh: nothing of the user's is in it
    t_start = time.perf_counter()
    lines = ["# camber demo", ""]

    # 1. derive -------------------------------------------------------------------------------
    progress("1/12 deriving the quarter car (Lagrange and Newton-Euler)")
    t0 = time.perf_counter()
    qc = model("quarter_car")
    t_derive = time.perf_counter() - t0
    qc_ne = model("quarter_car", method="newton-euler")
    rng = np.random.default_rng(1)
    x = qc.static_equilibrium() + rng.normal(0, 0.01, 4)
    A_l, _ = qc.linearize(x, [0.01, 100.0])
    A_n, _ = qc_ne.linearize(x, [0.01, 100.0])
    agree = float(np.max(np.abs(A_l - A_n)))
    with atomic_write(out / "quarter_car_equations.tex", force=force) as fh:
        fh.write(qc.latex())
    counts = qc.operation_counts()
    lines += ["## 1. Quarter car: derivation", "",
              "Mihon et al. (2018), seed 001: m_s = 320 kg, m_u = 42 kg, k_t = 225 kN/m, c_s = 2750 N s/m; "
              "k_s = 25 kN/m chosen (the seed gives none).", "",
              "```", str(qc), "```", "",
              f"Derived in {t_derive:.3f} s. Lagrange (energies, Rayleigh dissipation, virtual work) and "
              f"Newton-Euler give linearisations that differ by at most {agree:.2e} at a random state. "
              f"Operations: {counts}. LaTeX: `quarter_car_equations.tex`.", ""]

    # 2. compile and linearise -------------------------------------------------------------------
    progress("2/12 compiling (CasADi) and linearising about static equilibrium")
    t0 = time.perf_counter()
    cm, hit = compiled("quarter_car")
    t_compile = time.perf_counter() - t0
    p = dict(zip(cm.parameter_names, cm.defaults))
    x_eq = cm.static_equilibrium()
    A, _ = cm.linearize(x_eq)
    modes = _modes(A)
    tyre_static = p["k_t"] * -x_eq[1]
    w2 = np.roots([p["m_s"] * p["m_u"], -(p["k_s"] * p["m_u"] + (p["k_s"] + p["k_t"]) * p["m_s"]), p["k_s"] * p["k_t"]])
    f_undamped = sorted(np.sqrt(w2) / (2 * np.pi))
    lines += ["## 2. Compiled model, static equilibrium, modes", "",
              f"Compiled {'(from the on-disk cache)' if hit else '(first run; cached for the next)'} in "
              f"{t_compile:.3f} s; right-hand side {cm.info.get('rhs_instructions')} CasADi instructions.", "",
              "| quantity | camber | closed form |", "|---|---|---|",
              f"| tyre static deflection [mm] | {-x_eq[1] * 1e3:.3f} | (m_s+m_u) g / k_t = "
              f"{(p['m_s'] + p['m_u']) * p['g'] / p['k_t'] * 1e3:.3f} |",
              f"| suspension static deflection [mm] | {(x_eq[1] - x_eq[0]) * 1e3:.3f} | m_s g / k_s = "
              f"{p['m_s'] * p['g'] / p['k_s'] * 1e3:.3f} |",
              f"| static tyre load [N] | {tyre_static:.1f} | (m_s+m_u) g = {(p['m_s'] + p['m_u']) * p['g']:.1f} |",
              f"| body mode: modal / damped frequency [Hz], damping ratio | {modes[0][0]:.3f} / {modes[0][1]:.3f}, "
              f"{modes[0][2]:.3f} | undamped (c_s = 0) {f_undamped[0]:.3f} Hz; digest §1.8: 1.39 Hz, 0.43 |",
              f"| wheel-hop mode: modal / damped frequency [Hz], damping ratio | {modes[1][0]:.3f} / {modes[1][1]:.3f}, "
              f"{modes[1][2]:.3f} | undamped (c_s = 0) {f_undamped[1]:.3f} Hz; digest §1.8: 11.75 Hz, 0.45 |", ""]

    # 3. simulate ------------------------------------------------------------------------------
    progress("3/12 simulating a bump at 10 m/s and an ISO 8608 class C road at 20 m/s")
    inputs, T = maneuver_inputs(cm, "bump", 10.0)
    t = np.linspace(0, T, int(T / 1e-3) + 1)
    t0 = time.perf_counter()
    bump = simulate(cm, t, inputs)
    t_bump = time.perf_counter() - t0
    bump.to_csv(out / "quarter_car_bump.csv", force=force)
    names = ["z_s", "z_u", "road_height", "body_acceleration", "tyre_load", "suspension_deflection"]
    _save_plot(bump, out / "quarter_car_bump.png", names, "Quarter car: 80 mm bump at 10 m/s", force)
    inputs, T = maneuver_inputs(cm, "random-road", 20.0, 10.0)
    t = np.linspace(0, T, int(T / 1e-3) + 1)
    t0 = time.perf_counter()
    rr = simulate(cm, t, inputs)
    t_rr = time.perf_counter() - t0
    _save_plot(rr, out / "quarter_car_random_road.png", names,
               "Quarter car: ISO 8608 class C road at 20 m/s", force)
    rms_acc = float(np.sqrt(np.mean(rr["body_acceleration"] ** 2)))
    dyn_load = float(np.std(rr["tyre_load"]) / tyre_static)
    lines += ["## 3. Simulation (RK4, 1 ms step)", "",
              f"Bump, 3 s simulated in {t_bump:.3f} s: peak tyre load {bump['tyre_load'].max():.0f} N "
              f"({bump['tyre_load'].max() / tyre_static:.2f} x static), minimum {bump['tyre_load'].min():.0f} N"
              f"{' (the wheel leaves the road)' if bump['tyre_load'].min() <= 0 else ''}, peak body acceleration "
              f"{np.abs(bump['body_acceleration']).max():.2f} m/s^2.", "",
              "![bump](quarter_car_bump.png)", "",
              f"ISO 8608 class C road, 10 s simulated in {t_rr:.3f} s: RMS body acceleration {rms_acc:.3f} m/s^2, "
              f"dynamic tyre load coefficient (std / static) {dyn_load:.3f}, suspension travel range "
              f"{np.ptp(rr['suspension_deflection']) * 1e3:.1f} mm.", "",
              "![random road](quarter_car_random_road.png)", ""]

    # 4. half car ------------------------------------------------------------------------------
    progress("4/12 half car over the same bump")
    hc, _ = compiled("half_car")
    inputs, T = maneuver_inputs(hc, "bump", 10.0)
    t = np.linspace(0, T, int(T / 1e-3) + 1)
    half = simulate(hc, t, inputs)
    _save_plot(half, out / "half_car_bump.png",
               ["z", "theta", "front_tyre_load", "rear_tyre_load", "body_acceleration", "pitch_acceleration"],
               "Half car: 80 mm bump at 10 m/s", force)
    ph = dict(zip(hc.parameter_names, hc.defaults))
    lines += ["## 4. Half car", "",
              f"Body bounce and pitch over two wheels (a = {ph['a']} m, b = {ph['b']} m); the rear wheel meets the "
              f"bump {(ph['a'] + ph['b']) / 10.0:.2f} s after the front. Peak pitch {np.abs(half['theta']).max() * 180 / np.pi:.2f} deg, "
              f"peak front/rear tyre loads {half['front_tyre_load'].max():.0f} / {half['rear_tyre_load'].max():.0f} N.", "",
              "![half car](half_car_bump.png)", ""]

    # 5. tyres ---------------------------------------------------------------------------------
    progress(f"5/12 tyres: {DEMO_TIR} (Magic Formula) and Maalej's {DEMO_CLASSIC} (Table 3.3)")
    lines += _tyre_section(out, force)

    # 6. fitting --------------------------------------------------------------------------------
    progress("6/12 fitting: MF 6.1 to synthetic rig data; Pacejka 1987 and the polynomial to Maalej's data")
    lines += _fit_section(out, force, progress, final)

    # 7. C export -------------------------------------------------------------------------------
    progress("7/12 C export: the quarter car built with make and run natively")
    lines += _export_section(out, force, cm)

    # 8. suspension kinematics -----------------------------------------------------------------
    progress(f"8/12 suspension kinematics of the bundled '{DEMO_GEOMETRY}' geometry and its suspension derivatives")
    lines += _kinematics_section(out, force)

    # 9. full vehicle -------------------------------------------------------------------------
    progress("9/12 full vehicle: Maalej's Models A and B, braking from 48 mph and a lane change at 80 km/h")
    lines += _vehicle_section(out, force, progress)

    # 10. handling tests ----------------------------------------------------------------------
    progress("10/12 handling: ISO 3888-1 double lane change and FMVSS 126 sine with dwell on Model A")
    lines += _handling_section(out, force, progress)

    # 11. optimal control ---------------------------------------------------------------------
    progress("11/12 optimal control: the minimum-time ISO 3888-1 lane change on the single track")
    lines += _optimal_section(out, force, progress)

    # 12. a study --------------------------------------------------------------------------------
    progress(f"12/12 a study: spring rate and damping against ride comfort ({DEMO_STUDY}, local Dask cluster)")
    lines += _study_section(out, force, progress)
    lines += [f"Total demo time {time.perf_counter() - t_start:.1f} s.", ""]
    with atomic_write(out / "report.md", force=force) as fh:
        fh.write("\n".join(lines))
