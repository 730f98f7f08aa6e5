"""`camber demo` runs end to end and its report states numbers that match closed forms.

The demo runs once per session (the ``demo_run`` fixture of ``tests/conftest.py``); the tests here
read its output and never write into it.
"""

import re
import shutil

from camber.cli import main


def test_demo_writes_report_with_figures(demo_run):
    assert demo_run.status == 0, demo_run.stderr[-2000:]
    out, report = demo_run.out, demo_run.report
    for fig in re.findall(r"!\[[^\]]*\]\(([^)]+)\)", report):
        assert (out / fig).read_bytes()[:4] == b"\x89PNG"
    # 3 vehicle, 4 MF tyre, 1 classic tyre, 1 fit figure, 5 kinematics, 4 full vehicle, 3 ISO 3888-1, 4 FMVSS 126,
    # 4 minimum-time lane change, 2 study plots
    assert len(re.findall(r"!\[", report)) == 31
    # Maalej Table 3.3 curves: every computed value equals the digest's recomputed one in brackets
    pairs = re.findall(r"(-?\d+) \[(-?\d+)\]", report)
    assert len(pairs) == 12 and all(a == b for a, b in pairs)
    assert "Magic Formula 6.1" in report
    # fitting section: the MF fit reaches the noise level, written before its report; 1988 data fits
    # beat the published constants
    assert (out / "fit" / "mf61_fitted.tir").exists() and (out / "fit" / "mf61" / "report.md").exists()
    fy0 = re.search(r"\| fy0 \| Fy \| \d+ \| \d+ \| ([\d.]+) \|", report)
    noise = re.search(r"Fy ([\d.]+)", report.split("Noise standard deviations:")[1])
    assert fy0 and noise and abs(float(fy0.group(1)) / float(noise.group(1)) - 1) < 0.15
    sine = re.search(r"\| pacejka87 \| ([\d.]+) \| ([\d.]+) \|", report)
    assert sine and float(sine.group(1)) < float(sine.group(2))
    # the static tyre deflection row: camber's value equals the closed form to the printed digits
    row = re.search(r"tyre static deflection \[mm\] \| ([\d.]+) \| .* = ([\d.]+)", report)
    assert row and row.group(1) == row.group(2) == "15.778"
    body = re.search(r"body mode: .*? \| ([\d.]+) /", report)
    assert body and abs(float(body.group(1)) - 1.39) < 0.005        # digest §1.8, k_s = 25 kN/m
    # kinematics: Maalej's 2-D closed forms equal the general solver, the yaw column is a rigid rotation,
    # the derivative table has all 4 wheels and the design values are in the report
    agree = re.search(r"The general solver and the closed forms agree to ([\d.e+-]+), signs included", report)
    assert agree and float(agree.group(1)) < 1e-9
    yaw = re.search(r"contact point relative to the CG to ([\d.e+-]+) m/rad", report)
    assert yaw and float(yaw.group(1)) < 1e-12
    assert re.search(r"\| dcamber/droll \| - \| [\d.]+ \| [\d.]+ \| [\d.]+ \| [\d.]+ \|", report)
    assert re.search(r"\| roll-centre height \[mm\] \| [\d.]+ \| [\d.]+ \|", report)
    assert (out / "kinematics" / "suspension_derivatives_sae_in.csv").exists()


def test_demo_refuses_to_overwrite_and_force_replaces(demo_run, tmp_path, capsys, monkeypatch):
    """A second run into the same directory refuses before any work; ``--force`` replaces the report.

    The forced run's work is replaced by a stub (the full demo already ran once this session):
    what is tested is the overwrite check and the replacement, not the demo again."""
    import camber.demo

    out = tmp_path / "demo"
    shutil.copytree(demo_run.out, out)
    before = (out / "report.md").read_text()
    assert main(["demo", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "exists" in err and str(out) in err
    assert (out / "report.md").read_text() == before

    def stub(work, final, progress):
        (work / "report.md").write_text("# stub demo\n")

    monkeypatch.setattr(camber.demo, "_run_demo", stub)
    assert main(["demo", "--out", str(out), "--force"]) == 0
    assert (out / "report.md").read_text() == "# stub demo\n"


def test_demo_export_section_runs_the_native_build(demo_run):
    assert demo_run.status == 0, demo_run.stderr[-2000:]
    out, report = demo_run.out, demo_run.report
    m = re.search(r"Largest difference from `camber.simulate` on every state: ([\d.e+-]+)\.", report)
    assert m and float(m.group(1)) < 1e-9
    assert (out / "export" / "quarter_car" / "quarter_car_sim").exists()


# --- section 9: full vehicle (Maalej's Models A and B) -------------------------------------------
VEHICLE_FIGURES = ("trajectory.png", "speeds.png", "slips.png", "loads.png")
G = 9.80665


def _vehicle_run(demo_run, name: str, maneuver: str):
    """The demo's stored trajectory of ``name`` in ``maneuver`` and the compiled model (a cache hit:
    the demo compiled it in this session's cache), to find the columns by role."""
    import numpy as np

    from camber.models import compiled

    cm, _ = compiled(name)
    path = demo_run.out / "vehicle" / f"{name}_{maneuver}.csv"
    with open(path) as fh:
        header = fh.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    cols = {h: data[:, i] for i, h in enumerate(header)}

    def role(kind, r, **where):
        return cols[cm.find(kind, r, **where)]

    return cm, cols["t"], role


def _table_row(report: str, label: str) -> tuple[float, float]:
    m = re.search(re.escape(label) + r"[^|]*\| (-?[\d.]+) \| (-?[\d.]+) \|", report)
    assert m, f"row '{label}' missing from the full-vehicle section"
    return float(m.group(1)), float(m.group(2))


def test_demo_full_vehicle_section_writes_its_figures(demo_run):
    assert demo_run.status == 0, demo_run.stderr[-2000:]
    report = demo_run.report
    section = report.split("## 9. Full vehicle")[1]
    for fig in VEHICLE_FIGURES:
        assert f"](vehicle/{fig})" in section
        assert (demo_run.out / "vehicle" / fig).read_bytes()[:4] == b"\x89PNG"
    for name in ("maalej_a", "maalej_b"):
        for man in ("braking", "lane-change"):
            assert (demo_run.out / "vehicle" / f"{name}_{man}.csv").stat().st_size > 0


def test_demo_braking_decelerates_at_the_target_and_transfers_load_forward(demo_run):
    """0.4 g once the ramp is over (brake torques sized from the static loads); the normal loads sum
    to the weight; the front axle gains m a h / L (moment balance of the whole car, suspension-free);
    the nose dives."""
    import numpy as np

    from camber.maneuvers import BRAKING
    from camber.models import load_parameters

    assert demo_run.status == 0, demo_run.stderr[-2000:]
    p = {n: v.value for n, v in ((n, load_parameters("brookwood")[n]) for n in load_parameters("brookwood"))}
    m = p["m_s"] + 2 * p["m_uf"] + 2 * p["m_ur"]
    L = p["a"] + p["b"]
    printed = dict(zip(("maalej_a", "maalej_b"), _table_row(demo_run.report, "| deceleration after the ramp")))
    for name in ("maalej_a", "maalej_b"):
        cm, t, role = _vehicle_run(demo_run, name, "braking")
        U = role("state", "longitudinal_speed")
        assert abs(U[0] - 48 * 0.44704) < 1e-6                        # Maalej's 48 mph
        after = t >= BRAKING["start"] + BRAKING["ramp"] + 0.3
        decel = -np.polyfit(t[after], U[after], 1)[0]
        assert abs(decel / (0.4 * G) - 1) < 0.10, (name, decel)
        assert abs(decel - printed[name]) < 2e-3                      # the report states what was simulated
        loads = {w: role("output", "normal_load", wheel=w) for w in ("FL", "FR", "RL", "RR")}
        total = sum(loads.values())
        assert abs(total[0] / (m * G) - 1) < 0.01, (name, total[0], m * G)
        front = loads["FL"] + loads["FR"]
        # moment balance of the whole car about the rear contact line: dFz_front L = m a h, h the CG
        # height of the whole car (sprung CG h_wf above the wheel centres, wheel centres at the
        # loaded radius R - Fz/k_t, unsprung masses at the wheel centres)
        R = p["R_wf"] - m * G / 4 / p["k_tf"]
        h = (p["m_s"] * (p["h_wf"] + R) + (2 * p["m_uf"] + 2 * p["m_ur"]) * R) / m
        transfer = front[after].mean() - front[0]
        # (15 %: the pitch motion has not quite settled and the loaded radius changes with the load)
        assert abs(transfer / (m * decel * h / L) - 1) < 0.15, (name, transfer, m * decel * h / L)
        assert np.mean(role("state", "pitch_angle")[after]) > 0        # ISO 8855: + nose down


def test_demo_lane_change_returns_heading_and_offsets_left(demo_run):
    """One period of left-then-right steer: the car ends up displaced to the left (+Y) with its heading
    back near zero, in both models."""
    import numpy as np

    assert demo_run.status == 0, demo_run.stderr[-2000:]
    for name in ("maalej_a", "maalej_b"):
        cm, t, role = _vehicle_run(demo_run, name, "lane-change")
        psi, Y, r = role("state", "heading"), role("state", "position_y"), role("state", "yaw_rate")
        assert r[np.argmax(np.abs(r))] > 0                             # first (largest) yaw is to the left
        assert Y[-1] > 0.2, (name, Y[-1])
        assert abs(psi[-1]) < 0.15 * np.max(np.abs(psi)), (name, psi[-1], np.max(np.abs(psi)))


def test_demo_models_a_and_b_agree_in_braking_and_b_takes_the_larger_step(demo_run):
    """Maalej's T15 (forward speed and pitch velocity agree) and T7 (B's stable step is larger),
    from the stored trajectories and the report's stability table."""
    import numpy as np

    assert demo_run.status == 0, demo_run.stderr[-2000:]
    runs = {n: _vehicle_run(demo_run, n, "braking") for n in ("maalej_a", "maalej_b")}
    (_, t_a, ra), (_, t_b, rb) = runs["maalej_a"], runs["maalej_b"]
    assert np.array_equal(t_a, t_b)
    dU = np.max(np.abs(ra("state", "longitudinal_speed") - rb("state", "longitudinal_speed")))
    assert dU < 0.02 * 48 * 0.44704
    m = re.search(r"largest forward-speed difference ([\d.]+) m/s, largest pitch-rate difference ([\d.]+) deg/s",
                  demo_run.report)
    assert m and abs(float(m.group(1)) - dU) < 1e-3
    steps = {}
    for name in ("maalej_a", "maalej_b"):
        row = re.search(rf"\| {name} \| \d+ \| \d+ \| [^|]+ \| ([\d.]+) / ([\d.]+) \| ([\d.]+) \|", demo_run.report)
        assert row, name
        steps[name] = float(row.group(1))
        assert float(row.group(3)) <= min(float(row.group(1)), float(row.group(2)))   # ran within its limit
    assert steps["maalej_b"] > steps["maalej_a"]


# --- section 10: handling tests on Model A ------------------------------------------------------

def _csv(path):
    import numpy as np

    with open(path) as fh:
        header = fh.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, comments="#", ndmin=2)
    return {h: data[:, i] for i, h in enumerate(header)}


def test_demo_double_lane_change_stays_inside_the_cones(demo_run):
    """The verdict against the written trajectory: inside every gated section the reference point
    +- half the vehicle width (times cos(heading), a weaker bound than the footprint's corners)
    stays between the cones of cones.csv; the search's speed is at least the entry speed."""
    import json

    import numpy as np

    assert demo_run.status == 0, demo_run.stderr[-2000:]
    folder = demo_run.out / "handling" / "iso3888-1"
    meta = json.loads((folder / "metrics.json").read_text())
    assert meta["passed"] is True and meta["metrics"]["cone_hits"] == 0
    run, cones = _csv(folder / "simulation.csv"), _csv(folder / "cones.csv")
    w = meta["options"]["vehicle_width"]
    half = 0.5 * w * np.abs(np.cos(run["psi"]))
    for section in np.unique(cones["section"]):
        sel = cones["section"] == section
        x0, x1 = cones["x"][sel].min(), cones["x"][sel].max()
        left, right = cones["y"][sel].max(), cones["y"][sel].min()
        inside = (run["X"] >= x0) & (run["X"] <= x1)
        assert inside.any()
        assert np.all(run["Y"][inside] + half[inside] <= left + 1e-9), section
        assert np.all(run["Y"][inside] - half[inside] >= right - 1e-9), section
    speed = meta["metrics"]["highest_passing_speed"]
    assert speed >= meta["options"]["speed"] and f"{speed * 3.6:.1f} km/h" in demo_run.report


def test_demo_sine_with_dwell_verdict_follows_its_runs(demo_run):
    """FMVSS 126 S5.2 from the runs table: each ratio is the yaw rate at COS + t over the first peak
    after the steer reversal (signed: a yaw rate already past zero is within the limit), and the
    lateral-stability verdict is 'every ratio within 35 % / 20 %'."""
    import json

    import numpy as np

    assert demo_run.status == 0, demo_run.stderr[-2000:]
    folder = demo_run.out / "handling" / "sine-with-dwell"
    meta = json.loads((folder / "metrics.json").read_text())
    runs = _csv(folder / "runs.csv")
    for t in ("1_0", "1_75"):
        ratio = runs[f"yaw_rate_{t}"] / runs["yaw_rate_peak"]
        np.testing.assert_allclose(runs[f"yaw_rate_ratio_{t}"], ratio, rtol=1e-9, atol=1e-12)
    stable = bool(np.all(runs["yaw_rate_ratio_1_0"] <= 0.35) and np.all(runs["yaw_rate_ratio_1_75"] <= 0.20))
    assert meta["metrics"]["passed_lateral_stability"] is stable
    assert np.isclose(meta["metrics"]["max_yaw_rate_ratio_1_0"], runs["yaw_rate_ratio_1_0"].max())
    big = runs["scalar"] >= 5.0
    assert meta["metrics"]["passed_responsiveness"] is bool(np.all(runs["lateral_displacement"][big] >= 1.83))
    assert "sine-with-dwell" in demo_run.report.split("## 10. Handling")[1]


# --- section 11: the minimum-time lane change ------------------------------------------------------

def test_demo_minimum_time_lane_change_beats_the_driver_inside_the_cones(demo_run):
    """The optimum is no slower than the driver over the same lane, its replay through simulate
    reproduces the OCP trajectory, and the replay's footprint stays inside every gate (recomputed
    here from the written CSVs with the reference point +- half the width, a weaker bound)."""
    import json

    import numpy as np

    assert demo_run.status == 0, demo_run.stderr[-2000:]
    folder = demo_run.out / "optimal"
    meta = json.loads((folder / "metrics.json").read_text())["metrics"]
    assert meta["status"] == "Solve_Succeeded" and meta["passed"] is True
    assert meta["minimum_time"] < meta["driver_time"] and meta["replay_error"] < 1e-6
    ocp, rep = _csv(folder / "ocp.csv"), _csv(folder / "replay.csv")
    for name in ("X", "Y", "psi"):
        np.testing.assert_allclose(np.interp(ocp["t"], rep["t"], rep[name]), ocp[name], atol=1e-6)
    assert f"{meta['minimum_time']:.3f}" in demo_run.report.split("## 11. Optimal control")[1]


# --- section 12: the study -------------------------------------------------------------------------

def test_demo_study_ran_on_the_cluster_and_equals_the_manoeuvre(demo_run):
    """The study's table: 24 Latin-hypercube cases, none failed, run on a local Dask cluster (the
    test extra installs dask); two of its rows recomputed by the bump manoeuvre itself, one case at
    a time, agree to 1e-10; the report's best case is the table's."""
    import csv

    import numpy as np

    import camber

    assert demo_run.status == 0, demo_run.stderr[-2000:]
    rows = list(csv.DictReader((demo_run.out / "study" / "summary.csv").open()))
    assert len(rows) == 24 and not any(r["error"] for r in rows)
    section = demo_run.report.split("## 12. A study")[1]
    assert "local Dask cluster of 2 workers" in section
    cm, _ = camber.compiled("quarter_car")
    for r in (rows[0], rows[17]):
        own = camber.maneuver("bump", speed=10.0, duration=1.5).run(cm, params={"k_s": float(r["k_s"]),
                                                                             "c_s": float(r["c_s"])})
        for metric in ("weighted_rms_z", "dynamic_load_coefficient_FL", "working_space_FL"):
            np.testing.assert_allclose(float(r[metric]), own.metrics[metric], rtol=1e-10)
    best = min(rows, key=lambda r: float(r["weighted_rms_z"]))
    assert f"| most comfortable case | {float(best['k_s']):.0f} | {float(best['c_s']):.0f} |" in section
