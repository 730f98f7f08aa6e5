"""Tyre test data: the CSV reader (units, reports, errors), rig-log binning, synthetic data from a
.tir model, the bundled Maalej (1988) data in ISO-W, and the writer."""

import csv
import hashlib
import math
from pathlib import Path

import numpy as np
import pytest

from camber.io.tyre_data import (accepted_suffixes, bin_table, doubtful_mask, maalej1988_data, read_tyre_data,
                                 split_sweeps, synthetic_data, write_tyre_data)
from camber.ocp.fitting.data import CHANNELS, TyreData
from camber.symbolic.errors import CamberError
from camber.tyres import tyre

LBF = 4.4482216152605        # N
PSI = LBF / 0.0254 ** 2      # Pa
DATA = Path(__file__).parents[2] / "camber" / "data" / "maalej1988"


@pytest.fixture(scope="module")
def mf61():
    return tyre("mf61_example.tir")


def write(tmp_path, text, name="data.csv"):
    f = tmp_path / name
    f.write_text(text)
    return f


# --- reading --------------------------------------------------------------------------------------
def test_unit_suffixes_are_converted_to_si(tmp_path):
    f = write(tmp_path, "# rig 3, run 12\n"
                        "Fz_lbf,kappa_pct,alpha_deg,gamma_deg,vx_kmh,p_psi,Fx,Fy_lbf,Mz_Nm,Mx_J,time\n"
                        "1000,5,-4,2,36,30,1200,-100,12.5,3,0.01\n"
                        "500,-10,90,-1,72,15,-800,50,-4,1,0.02\n")
    d = read_tyre_data(f)
    assert list(d.lines) == [3, 4]
    assert np.allclose(d.inputs["Fz"], [1000 * LBF, 500 * LBF])
    assert np.allclose(d.inputs["kappa"], [0.05, -0.10])
    assert np.allclose(d.inputs["alpha"], np.radians([-4, 90]))
    assert np.allclose(d.inputs["gamma"], np.radians([2, -1]))
    assert np.allclose(d.inputs["vx"], [10.0, 20.0])
    assert np.allclose(d.inputs["p"], [30 * PSI, 15 * PSI])
    assert set(d.outputs) == {"Fx", "Fy", "Mz", "Mx"}
    assert np.allclose(d.outputs["Fy"], [-100 * LBF, 50 * LBF])
    assert np.allclose(d.outputs["Mz"], [12.5, -4.0]) and np.allclose(d.outputs["Fx"], [1200, -800])
    assert any("ignored column(s) time" in n for n in d.notes)
    only = read_tyre_data(f, channels=["Fy"])
    assert set(only.outputs) == {"Fy"} and any("ignored column(s) Fx, Mz_Nm, Mx_J, time" in n for n in only.notes)


def test_accepted_suffixes_are_documented_ones():
    assert set(accepted_suffixes("Fz")) >= {"N", "kN", "lbf", "kgf"} and "min" not in accepted_suffixes("Fz")
    assert set(accepted_suffixes("vx")) >= {"mph", "kmh", "mps"} and "ms" not in accepted_suffixes("vx")
    assert accepted_suffixes("Mz") == ["J", "Nm"] and accepted_suffixes("phit") == []


def test_bad_and_out_of_range_rows_are_reported_and_left_out(tmp_path):
    rows = ["Fz,kappa,alpha_deg,gamma_deg,p_kPa,Fy",   # line 1
            "4000,0,1,0,200,-100",                        # 2 kept
            "4000,0,nan,0,200,-100",                      # 3 NaN
            "-5,0,1,0,200,-100",                          # 4 Fz < 0
            "4000,0,1,0,200,",                            # 5 missing
            "4000,-1.5,1,0,200,-100",                     # 6 kappa < -1
            "4000,0,95,0,200,-100",                       # 7 |alpha| > 90 deg
            "4000,11,1,0,200,-100",                       # 8 kappa > 10
            "4000,0,1,-50,200,-100",                      # 9 |gamma| > 45 deg
            "4000,0,1,0,0,-100",                          # 10 p <= 0
            "abc,0,1,0,200,-100",                         # 11 non-numeric
            "-1,0,1,0,200,-100",                          # 12 Fz < 0
            "3000,0.1,-2,1,180,250"]                      # 13 kept
    d = read_tyre_data(write(tmp_path, "\n".join(rows) + "\n"))
    assert list(d.lines) == [2, 13]
    assert np.allclose(d.inputs["Fz"], [4000, 3000]) and np.allclose(d.outputs["Fy"], [-100, 250])
    nan_note, range_note = d.notes
    assert "data.csv: left out 3 row(s) with missing or non-numeric values (lines 3, 5, 11)" in nan_note
    assert range_note.startswith(f"{tmp_path / 'data.csv'}: left out 7 row(s) out of range (")
    for part in ("Fz < 0 at lines 4, 12", "kappa outside [-1, 10] at lines 6, 8", "|alpha| > 90 deg at line 7",
                 "|gamma| > 45 deg at line 9", "p <= 0 at line 10"):
        assert part in range_note


def test_report_lists_first_five_lines(tmp_path):
    text = "Fz,kappa,alpha,Fy\n" + "-1,0,0,0\n" * 7 + "1,0,0,0\n"
    d = read_tyre_data(write(tmp_path, text))
    assert list(d.lines) == [9]
    assert "left out 7 row(s) out of range (Fz < 0 at lines 2, 3, 4, 5, 6, ...)" in d.notes[0]


@pytest.mark.parametrize("text, needles", [
    ("Fz,kappa,Fy\n1,0,2\n", ["data.csv:1: missing column 'alpha'; found: Fz, kappa, Fy"]),
    ("Fz,kappa,alpha_degs,Fy\n1,0,2,3\n", ["data.csv:1: column 'alpha_degs'", "unknown unit suffix 'degs'",
                                           "rad, deg, rev"]),
    ("# comment\nFz,kappa,alpha,Fy_lbs\n1,0,2,3\n", ["data.csv:2: column 'Fy_lbs'", "unknown unit suffix 'lbs'"]),
    ("Fz_deg,kappa,alpha,Fy\n1,0,2,3\n", ["column 'Fz_deg'", "'deg' (rad) is not a unit of Fz (N)"]),
    ("Fz,kappa,alpha,Mz_lbf*ft\n1,0,2,3\n", ["column 'Mz_lbf*ft'", "accepted: J, Nm"]),
    ("Fz,kappa,alpha,Fy,Mz\n1,0,2,nan,1\n1,0,2,,2\n", ["data.csv:1: column 'Fy' has no numeric value"]),
    ("Fz,kappa,alpha,Fy,note\n1,0,2,3,a\n", ["column 'note' has no numeric value; every column must be numeric"]),
    ("Fz,kappa,alpha,gamma\n1,0,2,0\n",
     ["data.csv: no measured channel (Fx, Fy, Mx, My, Mz); found: Fz, kappa, alpha, gamma"]),
    ("Fz,kappa,alpha,alpha_deg,Fy\n1,0,2,3,4\n", ["data.csv:1: column 'alpha' given twice"]),
    ("Fz,kappa,alpha,Fy\n-1,0,0,0\n", ["data.csv: no usable rows (1 out of range: Fz < 0 at line 2)"]),
])
def test_read_errors_name_file_and_column(tmp_path, text, needles):
    f = write(tmp_path, text)
    with pytest.raises(CamberError) as e:
        read_tyre_data(f)
    for needle in needles:
        assert needle in str(e.value)
    assert "\n" not in str(e.value)


def test_missing_file_and_channel_requests(tmp_path):
    with pytest.raises(CamberError, match=r"nowhere\.csv: cannot read"):
        read_tyre_data(tmp_path / "nowhere.csv")
    f = write(tmp_path, "Fz,kappa,alpha,Fy\n1,0,0,0\n")
    with pytest.raises(CamberError, match=r"data\.csv:1: requested channel Mz not found; found: Fz, kappa, alpha, Fy"):
        read_tyre_data(f, channels=["Mz"])
    with pytest.raises(CamberError, match=r"data\.csv: unknown channel 'fy'; valid: Fx, Fy, Mx, My, Mz"):
        read_tyre_data(f, channels=["fy"])


def test_write_read_round_trip(tmp_path, mf61):
    d = synthetic_data(mf61, loads=(0.8, 1.2), cambers_deg=(0, 3), kappa=np.linspace(-0.2, 0.2, 5),
                       alpha_deg=np.linspace(-8, 8, 5), noise=0.02, seed=3, mode="all")
    f = write_tyre_data(tmp_path / "out" / "fit.csv", d)
    back = read_tyre_data(f)
    assert len(back) == len(d) and back.notes == []
    for k in d.inputs:
        assert np.array_equal(back.inputs[k], d.inputs[k]), k
    for c in CHANNELS:
        assert np.array_equal(back.outputs[c], d.outputs[c]), c
    assert f.read_text().startswith("# tyre data (camber.io.tyre_data)")
    with pytest.raises(CamberError, match="fit.csv: exists"):
        write_tyre_data(f, d)
    write_tyre_data(f, d.select(np.arange(len(d)) < 3), force=True)
    assert len(read_tyre_data(f)) == 3


# --- rig logs -------------------------------------------------------------------------------------
def rig_log(seed=0, n_sweep=400, n_ramp=10):
    """A continuous log: loads 2, 4, 6 kN x cambers 0, 2, 4 deg, each a two-period slip-angle sine
    (the (4 kN, 2 deg) one a sawtooth with a jump), joined by linear ramps of n_ramp points."""
    rng = np.random.default_rng(seed)
    conds = [(f, g) for g in np.radians((0.0, 2.0, 4.0)) for f in (2000.0, 4000.0, 6000.0)]
    Fz, ga, al, tag = [], [], [], []
    for j, (f, g) in enumerate(conds):
        if j:
            t = np.arange(1, n_ramp + 1) / (n_ramp + 1)
            f0, g0 = conds[j - 1]
            Fz.append(f0 + t * (f - f0))
            ga.append(g0 + t * (g - g0))
            al.append(np.zeros(n_ramp))
            tag.append(np.full(n_ramp, -1))
        t = np.arange(n_sweep) / n_sweep
        a = np.radians(-12 + 24 * ((2 * t) % 1.0)) if j == 4 else np.radians(12) * np.sin(4 * np.pi * t)
        Fz.append(f * (1 + 0.005 * rng.standard_normal(n_sweep)))
        ga.append(g + np.radians(0.02) * rng.standard_normal(n_sweep))
        al.append(a)
        tag.append(np.full(n_sweep, j))
    Fz, ga, al, tag = map(np.concatenate, (Fz, ga, al, tag))
    n = Fz.size
    data = TyreData({"Fz": Fz, "kappa": np.zeros(n), "alpha": al, "gamma": ga, "p": np.full(n, 83e3),
                     "vx": np.full(n, 11.1)}, {"Fy": -5e4 * al}, source="rig.csv")
    return data, tag, conds


def test_split_sweeps_recovers_bins_and_drops_ramps():
    data, tag, conds = rig_log()
    sweeps = split_sweeps(data)
    assert len(sweeps) == 9
    # ordered by load, then camber
    expected = sorted(conds, key=lambda c: (c[0], c[1]))
    for sw, (f, g) in zip(sweeps, expected):
        assert abs(sw.Fz - f) < 0.002 * f and abs(sw.gamma - g) < math.radians(0.01)
        assert sw.p == 83e3 and sw.vx == 11.1
        assert sw.n_kept == 400 == len(sw.data)
        j = conds.index((f, g))
        idx = sw.data.lines - 2                    # TyreData default lines: 2, 3, ...
        assert np.all(tag[idx] == j)               # only this condition's steady points, none of a ramp
        assert sw.n_segments == (2 if j == 4 else 5)   # sine: 5 monotonic sweeps; sawtooth: 2 (jump)
        assert sw.segment.size == sw.n_kept and np.all(np.diff(sw.segment) >= 0)
    ramps = int((tag < 0).sum())
    assert sum(s.n_dropped for s in sweeps) + sweeps.n_between == ramps
    assert sweeps.n_total == len(data)
    table = bin_table(sweeps)
    lines = table.splitlines()
    assert lines[0] == "Fz 1999 N, gamma 0.0 deg, p 83 kPa, vx 11.1 m/s: 400 points kept, 1 dropped"
    assert lines[-1].startswith("total: 9 bins, 3600 points kept") and f"(of {len(data)})" in lines[-1]
    assert "split_sweeps: Fz 1999 N" in sweeps[0].data.notes[-1]


def test_split_sweeps_steps_and_missing_conditions():
    data, tag, conds = rig_log(seed=1)
    # a load step larger than the spacing of the loads merges them: 3 camber bins only
    assert len(split_sweeps(data, load_step=5000.0)) == 3
    assert len(split_sweeps(data, camber_step=math.radians(0.5), load_step=500.0)) == 9
    with pytest.raises(CamberError, match="Fz step must be positive"):
        split_sweeps(data, load_step=0.0)
    bare = TyreData({k: data.inputs[k] for k in ("Fz", "kappa", "alpha", "gamma")}, data.outputs)
    sweeps = split_sweeps(bare)
    assert len(sweeps) == 9 and math.isnan(sweeps[0].p)
    assert sweeps[0].summary().startswith("Fz 1999 N, gamma 0.0 deg: 400 points kept")


# --- synthetic data -------------------------------------------------------------------------------
def test_synthetic_data_is_the_model_at_zero_noise(mf61):
    d = synthetic_data(mf61, noise=0.0, mode="all")
    fnomin = mf61.model.parameters["FNOMIN"].value
    assert len(d) == 3 * 3 * (41 + 41 + 41 * 41)
    assert np.allclose(np.unique(d.inputs["Fz"]), [0.5 * fnomin, fnomin, 1.5 * fnomin])
    assert np.allclose(np.unique(np.degrees(d.inputs["gamma"])), [0, 2, 4])
    assert np.all(d.inputs["p"] == mf61.defaults["p"]) and np.all(d.inputs["vx"] == mf61.defaults["vx"])
    ref = mf61.forces(*(d.inputs[k] for k in ("Fz", "kappa", "alpha", "gamma", "vx", "p")))
    for c in CHANNELS:
        assert np.array_equal(d.outputs[c], ref[c]), c
    fy0 = synthetic_data(mf61, noise=0.0, mode="fy0", loads=(1.0,), cambers_deg=(0,))
    assert len(fy0) == 41 and np.all(fy0.inputs["kappa"] == 0)
    assert fy0.outputs["Fy"][-1] < 0 < fy0.outputs["Fy"][0]     # ISO-W: positive alpha, negative Fy
    fx0 = synthetic_data(mf61, noise=0.0, mode="fx0", pressure=(2.0e5, 2.4e5))
    assert len(fx0) == 2 * 9 * 41 and np.all(fx0.inputs["alpha"] == 0)
    assert set(np.unique(fx0.inputs["p"])) == {2.0e5, 2.4e5}
    with pytest.raises(CamberError, match="unknown synthetic data mode 'fy'"):
        synthetic_data(mf61, mode="fy")


def test_synthetic_data_has_the_requested_noise(mf61):
    grid = dict(mode="combined", kappa=np.linspace(-0.3, 0.3, 25), alpha_deg=np.linspace(-15, 15, 25))
    exact = synthetic_data(mf61, noise=0.0, **grid)
    noisy = synthetic_data(mf61, noise=0.02, seed=5, **grid)
    again = synthetic_data(mf61, noise=0.02, seed=5, **grid)
    for c in CHANNELS:
        e = noisy.outputs[c] - exact.outputs[c]
        peak = np.max(np.abs(exact.outputs[c]))
        assert abs(np.std(e) / peak - 0.02) < 0.0015, c   # 5625 points: std error 0.00019
        assert abs(np.mean(e)) / peak < 0.001, c
        assert np.array_equal(again.outputs[c], noisy.outputs[c])
    assert not np.array_equal(synthetic_data(mf61, noise=0.02, mode="fy0", seed=6).outputs["Fy"],
                              synthetic_data(mf61, noise=0.02, mode="fy0", seed=5).outputs["Fy"])


def test_synthetic_data_from_a_file_name():
    d = synthetic_data("mf61_example.tir", loads=(1.0,), cambers_deg=(0,), noise=0.0)
    assert len(d) == 41 and "mf61_example" in d.source


# --- Maalej (1988) --------------------------------------------------------------------------------
def raw_rows(name):
    with open(DATA / name) as fh:
        return [r for r in csv.reader(line for line in fh if not line.startswith("#"))][1:]


def test_maalej1988_data_in_iso_w():
    data = maalej1988_data()
    assert set(data) == {"fx_vs_slip", "fy_vs_slip"}
    for name, channel, count in (("fx_vs_slip", "Fx", 40), ("fy_vs_slip", "Fy", 100)):
        d, raw = data[name], np.array(raw_rows(f"{name}.csv"), float)
        assert len(raw) == count == len(d)
        assert list(d.outputs) == [channel] and list(d.lines) == list(range(4, 4 + count))
        assert np.allclose(d.inputs["Fz"], 800 * LBF) and np.isclose(d.inputs["Fz"][0], 3558.577292)
        assert np.allclose(d.inputs["vx"], 20 * 0.44704) and np.allclose(d.inputs["p"], 28 * PSI)
        assert np.all(d.inputs["gamma"] == 0)
        assert np.allclose(d.inputs["alpha"], np.radians(raw[:, 0]))
        assert np.array_equal(d.inputs["kappa"], -raw[:, 1])            # kappa = -s
        assert np.allclose(np.abs(d.outputs[channel]), raw[:, 2] * LBF)
        assert np.all(d.outputs[channel] <= 0)                            # braking Fx < 0; alpha > 0 -> Fy < 0
    assert np.all(data["fy_vs_slip"].inputs["alpha"] > 0) and np.all(data["fx_vs_slip"].inputs["kappa"] <= 0)
    assert np.all(data["fx_vs_slip"].outputs["Fx"][data["fx_vs_slip"].inputs["kappa"] < 0] < 0)
    # doubtful values (README '?'): their line numbers in notes
    fx, fy = data["fx_vs_slip"], data["fy_vs_slip"]
    assert list(fx.lines[doubtful_mask(fx)]) == [26]
    assert list(fy.lines[doubtful_mask(fy)]) == [23, 24, 44, 45, 84, 96, 97, 100, 102]
    r = raw_rows("fy_vs_slip.csv")
    assert [(r[i - 4][0], r[i - 4][1]) for i in (23, 84, 102)] == [("2", "1.000"), ("16", "0.000"), ("16", "0.900")]
    assert any("8 deg may be 6 deg" in n for n in fy.notes)
    sel = fy.select(fy.inputs["alpha"] > math.radians(10))
    assert list(sel.lines[doubtful_mask(sel)]) == [84, 96, 97, 100, 102]


def test_bundled_maalej_files_match_their_readme():
    readme = (DATA / "README.md").read_text()
    for name in ("fx_vs_slip.csv", "fy_vs_slip.csv"):
        digest = hashlib.sha256((DATA / name).read_bytes()).hexdigest()
        assert f"`{name}`" in readme and digest in readme, name


# --- loads off the ground (Fz <= 0), implausible camber -------------------------------------------
def test_forces_warn_when_every_load_is_negative(mf61):
    from camber.symbolic.errors import CamberWarning

    fz = -np.array([3000.0, 4000.0, 5000.0])                  # SAE axes: z down, load negative
    with pytest.warns(CamberWarning) as record:
        out = mf61.forces(fz, 0.0, np.radians(3.0))
    (msg,) = [str(w.message) for w in record]
    assert "3 of 3 rows have Fz <= 0 (off the ground)" in msg and "SAE" in msg and "negate" in msg
    assert np.all(out["Fy"] == 0) and np.all(out["Fx"] == 0)   # what the warning explains
    with pytest.warns(CamberWarning, match="1 of 2 rows has Fz <= 0"):
        both = mf61.forces(np.array([0.0, 4000.0]), 0.0, np.radians(3.0))
    assert both["Fy"][0] == 0 and abs(both["Fy"][1]) > 1000


def test_forces_warn_on_camber_beyond_45_deg(mf61):
    from camber.symbolic.errors import CamberWarning

    with pytest.warns(CamberWarning, match=r"1 point has \|gamma\| > 45 deg \(up to 95 deg\)"):
        mf61.forces(4000.0, 0.0, 0.0, np.radians(95.0))


def test_tire_eval_says_how_many_rows_are_off_the_ground(tmp_path, capsys):
    from camber.cli import main

    grid = write(tmp_path, "Fz,kappa,alpha_deg,gamma_deg\n-4000,0,2,0\n-4000,0.05,2,1\n-6000,0,-4,95\n",
                 name="grid.csv")
    code = main(["tire", "eval", "mf61_example.tir", "--input", str(grid), "--output", str(tmp_path / "o.csv")])
    err = capsys.readouterr().err
    assert code == 0
    assert f"{grid}: 3 of 3 rows have Fz <= 0 (off the ground) (lines 2, 3, 4)" in err and "SAE" in err
    assert f"{grid}: 1 point has |gamma| > 45 deg (line 4)" in err
    assert err.count("Fz <= 0") == 1                          # said once, with the file, not per call


def test_tyre_data_reader_notes_zero_loads_and_sae_signs(tmp_path):
    from camber.symbolic.errors import CamberWarning

    with pytest.warns(CamberWarning, match=r"data\.csv: 1 of 1 rows? ha[sv]e? Fz <= 0|data\.csv: 1 row has Fz <= 0"):
        d = read_tyre_data(write(tmp_path, "Fz,kappa,alpha,Fy\n0,0,0.05,-10\n4000,0,0.05,-900\n"))
    assert list(d.lines) == [2, 3] and any("Fz <= 0" in n and "line 2" in n for n in d.notes)
    text = "Fz,kappa,alpha,Fy\n" + "-4000,0,0.05,900\n" * 3 + "4000,0,0.05,-900\n"
    with pytest.warns(CamberWarning, match="SAE"):
        d = read_tyre_data(write(tmp_path, text, name="sae.csv"))
    assert list(d.lines) == [5] and "negate it" in d.notes[-1]
    with pytest.raises(CamberError, match=r"no usable rows \(3 out of range: Fz < 0 at lines 2, 3, 4\).*SAE"):
        read_tyre_data(write(tmp_path, "Fz,kappa,alpha,Fy\n" + "-4000,0,0.05,900\n" * 3, name="all.csv"))
