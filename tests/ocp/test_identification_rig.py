"""Suspension derivatives identified from rig sweeps (Maalej §6.5): camber.ocp.identification.rig.

The "rig" is camber's own kinematics: the bundled ``sedan`` geometry swept in bounce and roll with
its contact points on the ground (the solution that ``camber.kinematics.suspension_derivatives``
differentiates by the implicit-function theorem), plus Gaussian noise of known sigma.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from camber.kinematics import KinematicSuspension, read_derivative_table, suspension_derivatives
from camber.ocp.identification.rig import (FILES, fit_polynomial, identify_derivatives, read_rig_sweep, rig_sweep,
                                           student_t_quantile, sweep_mode, write_rig_sweep)
from camber.symbolic.errors import CamberError

BOUNCE = np.linspace(-0.04, 0.04, 41)                 # m, an SPMD bounce stroke of +-40 mm
ROLL = np.radians(np.linspace(-3.0, 3.0, 41))         # rad, +-3 deg of body roll
SIGMA_L = 1e-4                                        # m (0.1 mm), noise on lengths
SIGMA_A = math.radians(0.01)                          # rad (0.01 deg), noise on angles


@pytest.fixture(scope="module")
def sedan():
    s = KinematicSuspension("sedan")
    return s, suspension_derivatives(s)


@pytest.fixture(scope="module")
def exact(sedan):
    """Noise-free sweeps (small strokes, for the polynomial to converge to the slope)."""
    s, _ = sedan
    return {"bounce": rig_sweep(s, "bounce", np.linspace(-0.02, 0.02, 41)),
            "roll": rig_sweep(s, "roll", np.radians(np.linspace(-1.0, 1.0, 41)))}


@pytest.fixture(scope="module")
def clean(sedan):
    """Noise-free sweeps over the realistic strokes (noise is added per realisation)."""
    s, _ = sedan
    return {"bounce": rig_sweep(s, "bounce", BOUNCE), "roll": rig_sweep(s, "roll", ROLL)}


def _noisy(clean: dict, rng: np.random.Generator, sigma_of=None) -> dict:
    out = {}
    for mode, cols in clean.items():
        d = {}
        for name, v in cols.items():
            if name == mode:
                d[name] = v
                continue
            sd = SIGMA_A if name.split("_")[0] in ("camber", "steer") else SIGMA_L
            if sigma_of is not None:
                sd = sigma_of(cols[mode], sd)
            d[name] = v + rng.normal(0.0, 1.0, v.shape) * sd
        out[mode] = d
    return out


def _entries(table):
    return [(w, k) for w in table.values for k in table.values[w]]


# ------------------------------------------------------------------------- noise-free recovery
def test_exact_data_recover_the_kinematic_derivatives(sedan, exact):
    """Without noise the slope converges to the implicit-function derivatives as the degree grows."""
    _, truth = sedan
    worst = {}
    for degree in (2, 4, 8):
        res = identify_derivatives(exact, degree=degree)
        entries = _entries(res.table)
        assert len(entries) == 2 * 7 * 4           # bounce and roll, 7 quantities, 4 wheels
        worst[degree] = max(abs(res.table.values[w][k] - truth.values[w][k]) for w, k in entries)
    assert worst[8] < 1e-9, worst
    assert worst[8] < worst[4] < worst[2], worst        # truncation error falls with the degree
    assert worst[2] > 1e-6                              # ... and degree 2 is visibly biased on +-20 mm


def test_side_signed_rig_angles_give_the_same_table(sedan):
    """SPMD camber (top outward +) and toe (toe-in +) converted on each side equal the rotations."""
    s, truth = sedan
    b = np.linspace(-0.02, 0.02, 41)
    cols = {"bounce": b}
    for w in ("FL", "FR", "RL", "RR"):
        cc = s.corner(w)
        P = cc.params(bounce=b)
        out = cc.outputs(cc.solve("ground", P), P)
        cols[f"camber_{w}"], cols[f"toe_{w}"] = out["camber"].ravel(), out["toe"].ravel()
    res = identify_derivatives({"bounce": cols}, degree=8, side_signed=True)
    for w in ("FL", "FR", "RL", "RR"):
        for q in ("camber", "steer"):
            assert res.table.values[w][(q, "bounce")] == pytest.approx(truth.values[w][(q, "bounce")], abs=1e-9)
    with pytest.raises(CamberError, match=r"toe_FL.*side_signed=True"):
        identify_derivatives({"bounce": cols}, degree=2)


# ------------------------------------------------------------------------- noise
@pytest.fixture(scope="module")
def realisations(clean):
    rng = np.random.default_rng(20261224)
    return [identify_derivatives(_noisy(clean, rng), degree=4) for _ in range(30)]


def test_noisy_estimates_within_three_sigma(sedan, realisations):
    _, truth = sedan
    first = realisations[0]
    entries = _entries(first.table)
    z = [abs(first.table.values[w][k] - truth.values[w][k]) / first.std[w][k] for w, k in entries]
    assert max(z) < 3.0, max(z)
    # the 95 % intervals (Student t, 36 dof) cover the truth about 95 % of the time
    hits = [r.interval[w][k][0] <= truth.values[w][k] <= r.interval[w][k][1] for r in realisations for w, k in entries]
    assert 0.92 < np.mean(hits) < 0.98, np.mean(hits)


def test_reported_sigma_matches_the_spread_over_realisations(realisations):
    entries = _entries(realisations[0].table)
    ratios = []
    for w, k in entries:
        est = np.array([r.table.values[w][k] for r in realisations])
        reported = np.mean([r.std[w][k] for r in realisations])
        ratios.append(np.std(est, ddof=1) / reported)
    ratios = np.array(ratios)
    assert np.all((ratios > 1 / 1.5) & (ratios < 1.5)), ratios
    assert abs(np.median(ratios) - 1.0) < 0.1, np.median(ratios)
    # the residual sigma estimated from the data is the noise put in
    f = realisations[0].fits[("camber", "bounce", "FL")]
    assert f.sigma == pytest.approx(SIGMA_A, rel=0.3) and not f.sigma_given
    assert f.r2 > 0.99 and f.residual_rms == pytest.approx(SIGMA_A, rel=0.3)


def test_weighted_least_squares_with_given_sigma(sedan, clean):
    """Per-point sigma (noise growing with the stroke): WLS std agrees with the spread and beats OLS."""
    _, truth = sedan
    grow = lambda x, sd: sd * (0.3 + 3.0 * np.abs(x) / np.abs(x).max())
    rng = np.random.default_rng(7)
    wls, ols, reported, chi2 = [], [], [], []
    for _ in range(30):
        data = _noisy({"bounce": clean["bounce"]}, rng, grow)["bounce"]
        data = {"bounce": data["bounce"], "camber_FL": data["camber_FL"], "camber_FL_sigma": grow(BOUNCE, SIGMA_A)}
        r = identify_derivatives({"bounce": data}, degree=4)
        f = r.fits[("camber", "bounce", "FL")]
        assert f.sigma_given
        wls.append(f.slope), reported.append(f.std), chi2.append(f.reduced_chi2)
        ols.append(identify_derivatives({"bounce": {k: v for k, v in data.items() if not k.endswith("sigma")}},
                                        degree=4).table.values["FL"][("camber", "bounce")])
    wls, ols = np.array(wls), np.array(ols)
    ratio = np.std(wls, ddof=1) / np.mean(reported)
    assert 1 / 1.5 < ratio < 1.5, ratio
    # OLS on the same data: its true variance (the sandwich (V'V)^-1 V' S V (V'V)^-1) is larger
    V = np.vander(BOUNCE, 5, increasing=True)
    A = np.linalg.pinv(V)
    ols_sd = math.sqrt(((A * grow(BOUNCE, SIGMA_A) ** 2) @ A.T)[1, 1])
    assert np.mean(reported) < 0.9 * ols_sd
    assert np.std(wls) < np.std(ols) and 1 / 1.5 < np.std(ols, ddof=1) / ols_sd < 1.5
    assert np.mean(chi2) == pytest.approx(1.0, abs=0.15)
    assert abs(np.mean(wls) - truth.values["FL"][("camber", "bounce")]) < 3 * np.mean(reported) / math.sqrt(30)
    # a scalar sigma by quantity gives the normal-quantile interval with the stated sigma
    r = identify_derivatives({"bounce": {"bounce": BOUNCE, "y_FL": clean["bounce"]["y_FL"] + 0.0}}, degree=4,
                             sigma={"y": SIGMA_L})
    f = r.fits[("y", "bounce", "FL")]
    assert f.sigma == SIGMA_L and f.interval[1] - f.slope == pytest.approx(1.959964 * f.std, rel=1e-6)


def test_fit_polynomial_against_numpy_polyfit():
    rng = np.random.default_rng(3)
    x = np.linspace(-0.05, 0.05, 25)
    y = 0.2 - 0.3 * x + 40 * x ** 2 + 900 * x ** 3 + rng.normal(0, 1e-4, x.size)
    coef, cov, st = fit_polynomial(x, y, 3)
    ref, ref_cov = np.polyfit(x, y, 3, cov=True)     # numpy >= 1.22 scales cov by RSS / (n - deg - 1) too
    assert np.allclose(coef, ref[::-1], rtol=1e-9, atol=1e-12)
    n, p = x.size, 4
    ref_cov = ref_cov[::-1, ::-1]
    assert np.allclose(np.diag(cov), np.diag(ref_cov), rtol=1e-8, atol=0)
    scale = np.sqrt(np.outer(np.diag(ref_cov), np.diag(ref_cov)))    # correlations: the zeros are round-off
    assert np.allclose(cov / scale, ref_cov / scale, rtol=0, atol=1e-9)
    assert st["dof"] == n - p and 0.99 < st["r2"] <= 1.0


def test_student_t_quantile_against_scipy():
    stats = pytest.importorskip("scipy.stats")
    for dof in (1, 2, 5, 18, 36, 200):
        for p in (0.6, 0.9, 0.975, 0.995, 0.1):
            assert student_t_quantile(p, dof) == pytest.approx(stats.t.ppf(p, dof), rel=1e-9, abs=1e-12)


def test_automatic_degree_by_aicc():
    """A cubic with noise: AICc picks 3 most of the time and never underfits; a line picks 1 mostly."""
    rng = np.random.default_rng(11)
    x = np.linspace(-0.04, 0.04, 41)
    cubic = 0.01 + 0.5 * x - 4 * x ** 2 + 800 * x ** 3
    picks = []
    for _ in range(40):
        res = identify_derivatives({"bounce": {"bounce": x, "z_FL": cubic + rng.normal(0, 1e-4, x.size),
                                               "y_FL": 0.3 * x + rng.normal(0, 1e-4, x.size)}}, degree="auto")
        picks.append((res.fits[("z", "bounce", "FL")].degree, res.fits[("y", "bounce", "FL")].degree))
    picks = np.array(picks)
    assert picks[:, 0].min() >= 3 and np.mean(picks[:, 0] == 3) > 0.6, picks[:, 0]
    assert np.mean(picks[:, 1] == 1) > 0.6, picks[:, 1]


# ------------------------------------------------------------------------- files and Model B
@pytest.fixture(scope="module")
def rig_files(tmp_path_factory, clean):
    d = tmp_path_factory.mktemp("rig")
    data = _noisy(clean, np.random.default_rng(5))
    write_rig_sweep(data["bounce"], d / "bounce.csv", comments=("virtual SPMD, sedan",))
    write_rig_sweep(data["roll"], d / "roll.csv")
    return d, data


def test_csv_round_trip_and_read_table_agree(rig_files):
    from camber.io.table import read_table
    d, data = rig_files
    mine = read_rig_sweep(d / "roll.csv", "roll")
    table = read_table(d / "roll.csv")
    assert table.units["roll"] == "deg" and table.units["camber_FL"] == "deg" and table.units["y_FL"] == "mm"
    for name, v in data["roll"].items():
        assert np.allclose(mine[name], v, rtol=1e-13, atol=1e-16)
        assert np.allclose(table.columns[name], v, rtol=1e-13, atol=1e-16)
    a = identify_derivatives({"roll": d / "roll.csv"}, degree=3)
    b = identify_derivatives({"roll": table}, degree=3)
    for w, k in _entries(a.table):
        assert a.table.values[w][k] == pytest.approx(b.table.values[w][k], rel=1e-10, abs=1e-13)
    assert a.fits[("camber", "roll", "FL")].column == "camber_FL_deg"


def test_mode_from_the_file(rig_files, tmp_path):
    d, data = rig_files
    assert sweep_mode(d / "bounce.csv") == "bounce" and sweep_mode(d / "roll.csv") == "roll"
    a = identify_derivatives([d / "roll.csv", d / "bounce.csv"], degree=3)
    b = identify_derivatives({"bounce": d / "bounce.csv", "roll": d / "roll.csv"}, degree=3)
    assert a.table.values == b.table.values
    # a roll test that also logs the (held) body heave: the monotonic column is the mode
    roll = dict(data["roll"], bounce=np.full(ROLL.size, 1e-5))
    write_rig_sweep({"bounce": roll.pop("bounce"), **roll}, tmp_path / "roll_heave.csv")
    assert sweep_mode(tmp_path / "roll_heave.csv") == "roll"
    with pytest.raises(CamberError, match=r"a second bounce sweep"):
        identify_derivatives([d / "bounce.csv", d / "bounce.csv"])
    with pytest.raises(CamberError, match=r"no_mode.csv: no mode column"):
        identify_derivatives([_write(tmp_path / "no_mode.csv", "t_s,camber_FL_deg\n0,1\n1,2\n")])


def test_saved_table_loads_into_model_b(rig_files, tmp_path):
    from camber.symbolic.kinematics.derivatives import SuspensionDerivatives
    from camber.symbolic.vehicles.maalej_b import model_b_parameters
    d, _ = rig_files
    res = identify_derivatives({"bounce": d / "bounce.csv", "roll": d / "roll.csv"}, degree=4)
    paths = res.save(tmp_path / "out")
    assert {p.name for p in paths.values()} == set(FILES.values())
    table = read_derivative_table(paths["table"])
    assert isinstance(table, SuspensionDerivatives)
    for w, k in _entries(res.table):
        assert table.values[w][k] == res.table.values[w][k]          # written with repr: exact
    ps = model_b_parameters(derivatives=table)
    direct = model_b_parameters(derivatives=res.table)
    for w in ("FL", "FR", "RL", "RR"):
        for q, m in (("z", "bounce"), ("y", "bounce"), ("camber", "bounce"), ("steer", "bounce"),
                     ("x", "roll"), ("y", "roll"), ("z", "roll"), ("camber", "roll"), ("steer", "roll")):
            name = SuspensionDerivatives.symbol(q, m, w).name
            assert ps[name].value == res.table.values[w][(q, m)] == direct[name].value
    assert ps["F0_f"].value == direct["F0_f"].value > 0
    # the uncertainty files: one row per derivative and wheel, the same numbers
    doc = json.loads(paths["json"].read_text())
    assert len(doc["rows"]) == len(res.rows()) == 56
    row = next(r for r in doc["rows"] if r["derivative"] == "dcamber/droll" and r["wheel"] == "RR")
    assert row["std"] == res.std["RR"][("camber", "roll")] and row["ci95_low"] < row["value"] < row["ci95_high"]
    lines = [x for x in paths["uncertainty"].read_text().splitlines() if not x.startswith("#")]
    assert lines[0].startswith("derivative,unit,wheel,value,std,ci95_low,ci95_high") and len(lines) == 57
    with pytest.raises(CamberError, match="exists"):
        res.save(tmp_path / "out")
    res.save(tmp_path / "out", force=True)
    assert not list((tmp_path / "out").glob(".*.tmp"))


# ------------------------------------------------------------------------- bad input
def _write(path, text):
    path.write_text(text)
    return path


@pytest.mark.parametrize("text, match", [
    ("x_FL_mm,camber_FL_deg\n0,0\n1,1\n2,2\n3,3\n", r"no 'bounce' column"),
    ("bounce_mm,load_N\n-1,0\n0,1\n1,2\n2,3\n", r"no measured columns"),
    ("bounce_mm,camber_FL_deg\n-1,0\n0,nan\n1,2\n2,3\n", r":3: column 'camber_FL_deg': missing or non-numeric value 'nan'"),
    ("bounce_mm,camber_FL_deg\n-1,0\n0,\n1,2\n2,3\n", r":3: column 'camber_FL_deg': missing"),
    ("bounce_mm,camber_FL_deg\n-1,0\n1,1\n0,2\n2,3\n", r":4: column 'bounce_mm' is not strictly monotonic"),
    ("bounce_mm,camber_FL_deg\n-1,0\n0,1\n1,2\n", r"column 'bounce_mm': 3 points are too few for a degree-2"),
    ("bounce_mm,camber_FL_deg\n1,0\n2,1\n3,2\n4,3\n", r"column 'bounce_mm' spans .* not the design point 0"),
    ("bounce_mm,camber_FL_mm\n-1,0\n0,1\n1,2\n2,3\n", r"column 'camber_FL_mm': unit 'mm' is m, but camber is an angle"),
    ("bounce_deg,camber_FL_deg\n-1,0\n0,1\n1,2\n2,3\n", r"column 'bounce_deg': unit 'deg' is rad, but the mode"),
    ("bounce_mm,y_FL_furlong\n-1,0\n0,1\n1,2\n2,3\n", r"column 'y_FL_furlong'.*furlong"),
    ("bounce_mm,camber_FL_deg,camber_FL_rad\n-1,0,0\n0,1,0\n1,2,0\n2,3,0\n", r"camber_FL given twice"),
    ("bounce_mm,camber_FL_deg\n-1,0\n0,1,4\n1,2\n2,3\n", r":3: expected 2 cells, got 3"),
])
def test_bad_files_name_the_file_and_column(tmp_path, text, match):
    path = _write(tmp_path / "sweep_bounce.csv", text)
    with pytest.raises(CamberError, match=match) as err:
        identify_derivatives({"bounce": path}, degree=2)
    msg = str(err.value)
    assert "sweep_bounce.csv" in msg and "\n" not in msg


def test_bad_arguments(tmp_path):
    ok = {"bounce": np.linspace(-1, 1, 9) * 0.01, "z_FL": np.linspace(-1, 1, 9) * 0.01}
    with pytest.raises(CamberError, match="unknown mode 'heave'"):
        identify_derivatives({"heave": ok})
    with pytest.raises(CamberError, match="degree must be an integer >= 1 or 'auto'"):
        identify_derivatives({"bounce": ok}, degree=0)
    with pytest.raises(CamberError, match="no such file"):
        identify_derivatives({"bounce": tmp_path / "missing.csv"})
    with pytest.raises(CamberError, match="sigma for z_FL must be a positive number"):
        identify_derivatives({"bounce": ok}, sigma={"z": -1.0})
    with pytest.raises(CamberError, match=r"column 'z_FL_mm': columns given as a mapping are SI"):
        identify_derivatives({"bounce": {"bounce": ok["bounce"], "z_FL_mm": ok["z_FL"]}})
    with pytest.raises(CamberError, match=r"bounce data \(index 8\): column 'z_FL': missing or non-finite"):
        identify_derivatives({"bounce": {"bounce": ok["bounce"], "z_FL": np.r_[ok["z_FL"][:-1], np.nan]}})
