"""Tyre test data importers (TYDEX .tdx, FSAE TTC .dat/.mat) and pandas DataFrames.

* Round trips: data written by ``write_tydex`` / ``write_ttc`` (in non-SI units and, for the TTC,
  SAE signs) read back by ``read_tyre_data`` to the values written.
* Hand-written files in the documented layouts read to values worked out by hand (unit factors,
  constants broadcast, C-axis forces rotated by the inclination, SAE -> ISO-W signs).
* The SAE -> ISO-W conversion agrees with physics: a TTC row at negative SAE slip angle with
  positive SAE lateral force becomes a positive ISO-W slip angle with the Fy and Mz signs that
  mf61_example.tir (an ISO-W model) gives at that slip angle.
* A fit from a .tdx file equals the fit from the same data as CSV (Python API and ``camber fit``);
  a DataFrame reads and fits exactly as the CSV it would be saved as.
* The camber sign (``gamma = IA``), which the round trip cannot check (it applies TTC_SIGNS both
  ways): the ISO-W inclination is a rotation about x, so gamma > 0 tilts the top of the wheel to
  -y (right); mf61_example.tir's camber stiffness Kygamma0 = Fz (PKY6 + PKY7 dfz) (Pacejka 2012,
  Eq. 4.E30; the evaluator's dFy/dgamma) is negative, a thrust towards the lean; a TTC row whose
  tilt and force are that state seen in SAE axes (the frame turned 180 deg about x) must read as
  gamma = +3 deg with the model's Fy.
* TYDEX: TYRESIDE and unused constants are kept in the notes.
* Bad files end in one-line CamberErrors naming the file, line and channel (a TTC file without its
  units row included: its first data row is never read as units).
"""

from __future__ import annotations

import math
import sys

import numpy as np
import pytest

import camber
from camber.cli import main
from camber.io.tir import read_tir
from camber.io.ttc import TTC_SIGNS, read_ttc, write_ttc
from camber.io.tydex import parse_tydex, read_tydex, write_tydex
from camber.io.tyre_data import read_tyre_data, synthetic_data, write_tyre_data
from camber.ocp.fitting.data import TyreData
from camber.symbolic.errors import CamberError
from camber.tyres import _resolve, tyre

DEG = math.pi / 180.0


@pytest.fixture(scope="module")
def data() -> TyreData:
    """Lateral sweeps of mf61_example.tir: 3 loads x 2 cambers x 15 slip angles, 1 % noise."""
    return synthetic_data(noise=0.01, loads=(0.6, 1.0, 1.4), cambers_deg=(0.0, 3.0),
                          alpha_deg=np.linspace(-12.0, 12.0, 15), seed=3)


@pytest.fixture(scope="module")
def mf61():
    return tyre("mf61_example.tir")


def same(a: TyreData, b: TyreData, rtol: float = 1e-13):
    assert sorted(a.inputs) == sorted(b.inputs) and sorted(a.outputs) == sorted(b.outputs)
    for k in a.inputs:
        np.testing.assert_allclose(a.inputs[k], b.inputs[k], rtol=rtol, atol=1e-12, err_msg=k)
    for k in a.outputs:
        np.testing.assert_allclose(a.outputs[k], b.outputs[k], rtol=rtol, atol=1e-12, err_msg=k)


def one_line(exc) -> str:
    text = str(exc.value)
    assert "\n" not in text, text
    return text


# --- TYDEX ------------------------------------------------------------------------------------------
def test_tydex_round_trip_in_file_units(tmp_path, data):
    path = write_tydex(tmp_path / "lat.tdx", data, units={"alpha": "deg", "gamma": "deg", "Fz": "kN", "p": "kPa",
                                                         "vx": "km/h", "kappa": "%", "Mz": "kNm"})
    back = read_tyre_data(path)
    same(data, back)
    np.testing.assert_array_equal(back.lines, parse_tydex(path).lines)
    tdx = parse_tydex(path)
    assert tdx.complete and tdx.header["RELEASE"].value == "1.3"
    # inputs held constant are constants, not channels; the written numbers are in the file's units
    assert set(tdx.constants) == {"LONGSLIP", "LONGVEL", "INFLPRES"}
    assert [c.name for c in tdx.channels] == ["MEASNUMB", "FZW", "SLIPANGL", "INCLANGL", "FXW", "FYW", "MXW",
                                              "MYW", "MZW"]
    np.testing.assert_allclose(tdx.channel("FZW"), data.inputs["Fz"] / 1000.0, rtol=1e-15)
    np.testing.assert_allclose(tdx.channel("SLIPANGL"), np.degrees(data.inputs["alpha"]), rtol=1e-13, atol=1e-12)
    assert tdx.constants["INFLPRES"].value == pytest.approx(data.inputs["p"][0] / 1000.0, rel=1e-15)
    with pytest.raises(CamberError, match="exists"):
        write_tydex(path, data)


HAND_TDX = """\
**HEADER
RELEASE   Release of TYDEX-Format                 1.3
MEASID    Measurement ID                          hand_01
**COMMENTS
hand-written: units and factors exercised
**CONSTANTS
INFLPRES  Inflation pressure            kPa       220
LONGVEL   Longitudinal velocity         km/h      60
INCLANGL  Inclination angle             deg       2
TYRESIDE  Tyre side                               LEFT
**MEASURCHANNELS
! name    description                   unit      factor
MEASNUMB  Number of measurement         -         1
RUNTIME   Run time                      s         0.01
FZW       Vertical force                kN        1
SLIPANGL  Slip angle                    deg       1
LONGSLIP  Longitudinal slip             %         1
FYW       Lateral force                 N         1000
MZW       Aligning moment               Nm        1
**MEASURDATA
1  0   4.0   4.0   0.0  -3.2   55.0
2  1   4.0  -4.0  -5.0   3.1  -54.0
3  2   2.5   1.0   2.5  -0.9   20.0
**END
"""


def test_tydex_hand_written_file(tmp_path):
    path = tmp_path / "hand.tdx"
    path.write_text(HAND_TDX)
    d = read_tyre_data(path)
    np.testing.assert_allclose(d.inputs["Fz"], [4000.0, 4000.0, 2500.0])          # kN -> N
    np.testing.assert_allclose(d.inputs["alpha"], np.array([4.0, -4.0, 1.0]) * DEG)
    np.testing.assert_allclose(d.inputs["kappa"], [0.0, -0.05, 0.025])            # % -> fraction
    np.testing.assert_allclose(d.inputs["gamma"], 2.0 * DEG)                       # a constant, broadcast
    np.testing.assert_allclose(d.inputs["p"], 220e3)
    np.testing.assert_allclose(d.inputs["vx"], 60.0 / 3.6)
    np.testing.assert_allclose(d.outputs["Fy"], [-3200.0, 3100.0, -900.0])        # factor 1000
    np.testing.assert_allclose(d.outputs["Mz"], [55.0, -54.0, 20.0])
    np.testing.assert_array_equal(d.lines, [21, 22, 23])
    assert parse_tydex(path).constants["TYRESIDE"].value == "LEFT"
    assert any(n.endswith("hand.tdx:10: TYRESIDE = 'LEFT': measured mounted on the left; the data are kept as "
                          "measured (ISO-W, not mirrored), so a .tir fitted from them should state "
                          "TYRESIDE = 'LEFT'") for n in d.notes), d.notes
    assert any("MEASID hand_01" in n for n in d.notes)
    assert any("ignored column(s) MEASNUMB, RUNTIME" in n for n in d.notes)
    # the same file with the entries separated by single blanks (not in fixed columns)
    loose = "\n".join(" ".join(line.split()) for line in HAND_TDX.splitlines())
    (tmp_path / "loose.tdx").write_text(loose)
    same(d, read_tydex(tmp_path / "loose.tdx"))


def test_tydex_keeps_tyreside_and_unused_constants_in_the_notes(tmp_path):
    """A RIGHT side given in the header, a constant that a channel also carries and one camber does
    not model: none of them silently dropped."""
    text = (HAND_TDX.replace("TYRESIDE  Tyre side                               LEFT\n", "")
            .replace("MEASID    Measurement ID                          hand_01\n",
                     "MEASID    Measurement ID                          hand_01\n"
                     "TYRESIDE  Tyre side                               RIGHT\n")
            .replace("INCLANGL  Inclination angle             deg       2\n",
                     "INCLANGL  Inclination angle             deg       2\n"
                     "FZW       Vertical force                kN        9\n"
                     "AMBTEMP   Ambient temperature           degC      21\n"))
    d = read_tydex(_tdx(tmp_path, text, "right.tdx"))
    np.testing.assert_allclose(d.inputs["Fz"], [4000.0, 4000.0, 2500.0])     # the channel, not the constant
    side = [n for n in d.notes if "TYRESIDE" in n and "header" not in n]
    assert len(side) == 1 and "right.tdx:4: TYRESIDE = 'RIGHT': measured mounted on the right" in side[0]
    assert any(n.endswith("right.tdx: constants not used: FZW = 9 kN, AMBTEMP = 21 degC") for n in d.notes), d.notes
    unknown = read_tydex(_tdx(tmp_path, HAND_TDX.replace("               LEFT", "            UNKNOWN"), "u.tdx"))
    assert any("u.tdx:10: TYRESIDE = 'UNKNOWN' (no side stated" in n for n in unknown.notes)


def test_tydex_c_axis_forces_are_rotated_by_the_inclination(tmp_path):
    """A purely vertical force F (W axes) seen in C axes tilted by gamma is (F sin g, F cos g); the
    reader must give back Fy_W = 0, Fz_W = F."""
    g = np.array([0.0, 2.0, 4.0, -3.0])
    F = np.array([3000.0, 3000.0, 4000.0, 5000.0])
    rows = "\n".join(f"{i + 1} {gi} 1.0 0.0 {float(f * math.sin(gi * DEG))!r} {float(f * math.cos(gi * DEG))!r}"
                     for i, (gi, f) in enumerate(zip(g, F)))
    text = ("**HEADER\n**CONSTANTS\nLONGSLIP  Longitudinal slip             -         0\n**MEASURCHANNELS\n"
            "MEASNUMB  Number                        -         1\nINCLANGL  Inclination angle             deg       1\n"
            "SLIPANGL  Slip angle                    deg       1\nLONGVEL   Speed                         m/s       1\n"
            "FY        Lateral force (C)             N         1\nFZ        Vertical force (C)            N         1\n"
            f"**MEASURDATA\n{rows}\n**END\n")
    (tmp_path / "c.tdx").write_text(text)
    d = read_tydex(tmp_path / "c.tdx")
    np.testing.assert_allclose(d.outputs["Fy"], 0.0, atol=1e-9)
    np.testing.assert_allclose(d.inputs["Fz"], F, rtol=1e-14)
    assert any("C-axis channel FY" in n for n in d.notes)


def _tdx(tmp_path, text, name="bad.tdx"):
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.mark.parametrize("edit, pattern", [
    (lambda t: t.replace("2  1   4.0  -4.0  -5.0   3.1  -54.0", "2  1   4.0  -4.0  -5.0   3.1"),
     r"bad\.tdx:22: data row has 6 values, the channel table \(lines 13-19\) has 7"),
    (lambda t: t.replace("-3.2   55.0", "-3.2   x55"), r"bad\.tdx:21: channel 'MZW': 'x55' is not a number"),
    (lambda t: t.replace("deg       1\nLONGSLIP", "degs      1\nLONGSLIP"),
     r"bad\.tdx:16: channel 'SLIPANGL': unknown unit 'degs' for alpha"),
    (lambda t: t.replace("FZW       Vertical force                kN", "FZW       Vertical force                kPa"),
     r"bad\.tdx:15: channel 'FZW': unit 'kPa' is Pa, but Fz is in N"),
    (lambda t: t.replace("FZW ", "XXX "), r"bad\.tdx: missing Fz \(FZW or FZ\): neither a channel nor a constant"),
    (lambda t: t.replace("Nm        1\n", "Nm        1  0.5  0\n"),
     r"bad\.tdx:19: channel 'MZW': nonzero offsets \(0.5, 0\) are not supported"),
    (lambda t: t.replace("kPa       220", "kPa       high"), r"bad\.tdx:7: constant 'INFLPRES': 'high' is not a number"),
    (lambda t: t.replace("**MEASURCHANNELS", "**MEASURCHANELS"), r"bad\.tdx:11: unknown block '\*\*MEASURCHANELS'"),
])
def test_tydex_bad_files(tmp_path, edit, pattern):
    text = edit(HAND_TDX)
    assert text != HAND_TDX
    with pytest.raises(CamberError) as exc:
        read_tyre_data(_tdx(tmp_path, text))
    assert __import__("re").search(pattern, one_line(exc)), one_line(exc)


def test_tydex_truncated_file_warns(tmp_path):
    path = _tdx(tmp_path, HAND_TDX.replace("**END\n", ""), "cut.tdx")
    with pytest.warns(camber.symbolic.errors.CamberWarning, match=r"cut\.tdx: no \*\*END line.*line 23"):
        d = read_tydex(path)
    assert len(d) == 3


# --- FSAE TTC -------------------------------------------------------------------------------------
def test_ttc_round_trips(tmp_path, data):
    t = np.arange(len(data)) * 0.01
    for name in ("run.dat", "run.mat"):
        path = write_ttc(tmp_path / name, data, time=t, header="Run 1: synthetic")
        back = read_tyre_data(path)
        same(data, back)
        assert any("ignored column(s) ET" in n for n in back.notes)
    # the file holds SAE signs and TTC units
    names, units = (tmp_path / "run.dat").read_text().splitlines()[1:3]
    assert names.split("\t")[:4] == ["ET", "FZ", "SR", "SA"] and units.split("\t")[:4] == ["s", "N", "none", "deg"]
    raw = np.loadtxt(tmp_path / "run.dat", skiprows=3, delimiter="\t")
    np.testing.assert_allclose(raw[:, 1], -data.inputs["Fz"])
    np.testing.assert_allclose(raw[:, 3], -np.degrees(data.inputs["alpha"]), atol=1e-12)


def test_ttc_mat_as_distributed_without_channel_struct(tmp_path, data):
    """Variables only (no ``channel`` struct): metric TTC units assumed; a ``units`` override reads US units."""
    import scipy.io

    n = len(data)
    sae = {"ET": np.arange(n) * 0.01, "FZ": -data.inputs["Fz"], "SA": -np.degrees(data.inputs["alpha"]),
           "IA": np.degrees(data.inputs["gamma"]), "SR": data.inputs["kappa"], "SL": data.inputs["kappa"] * 0.9,
           "V": data.inputs["vx"] * 3.6, "P": data.inputs["p"] / 1e3, "FX": data.outputs["Fx"],
           "FY": -data.outputs["Fy"], "MZ": -data.outputs["Mz"], "MX": data.outputs["Mx"], "N": np.full(n, 500.0)}
    scipy.io.savemat(tmp_path / "ttc.mat", {k: v.reshape(-1, 1) for k, v in sae.items()} | {"source": "Round 9"})
    d = read_ttc(tmp_path / "ttc.mat")
    np.testing.assert_allclose(d.inputs["Fz"], data.inputs["Fz"])
    np.testing.assert_allclose(d.inputs["alpha"], data.inputs["alpha"], atol=1e-15)
    np.testing.assert_allclose(d.outputs["Fy"], data.outputs["Fy"])
    np.testing.assert_allclose(d.outputs["Mz"], data.outputs["Mz"])
    np.testing.assert_array_equal(d.lines, np.arange(1, n + 1))
    np.testing.assert_allclose(read_ttc(tmp_path / "ttc.mat", slip="SL").inputs["kappa"], 0.9 * data.inputs["kappa"])
    us = read_ttc(tmp_path / "ttc.mat", units={"FZ": "lb", "P": "psi", "V": "mph", "MZ": "ft-lb"})
    np.testing.assert_allclose(us.inputs["Fz"], data.inputs["Fz"] * 4.4482216152605)
    np.testing.assert_allclose(us.inputs["p"], data.inputs["p"] / 1e3 * 6894.757293168361)
    np.testing.assert_allclose(us.inputs["vx"], data.inputs["vx"] * 3.6 * 0.44704)
    np.testing.assert_allclose(us.outputs["Mz"], data.outputs["Mz"] * 1.3558179483314003)


HAND_DAT = ("Run 3: hand example, SAE axes\n"
            "ET\tV\tN\tSA\tIA\tP\tFX\tFY\tFZ\tMX\tMZ\tSR\tSL\tTSTC\n"
            "s\tkph\trpm\tdeg\tdeg\tkPa\tN\tN\tN\tN-m\tN-m\tnone\tnone\tdeg C\n"
            "0.00\t40.0\t300\t-4.0\t1.0\t83.0\t-10.0\t1500.0\t-1000.0\t-12.0\t-20.0\t0.0\t0.0\t45.2\n"
            "0.01\t40.0\t300\t4.0\t-1.0\t83.0\t-12.0\t-1490.0\t-1010.0\t11.0\t19.0\t-0.02\t-0.021\t45.3\n"
            "0.02\t40.0\t300\t0.0\t0.0\t83.0\t-11.0\t5.0\t25.0\t0.0\t0.0\t0.0\t0.0\t45.3\n")


def test_ttc_sae_to_iso_by_hand(tmp_path, mf61):
    path = tmp_path / "hand.dat"
    path.write_text(HAND_DAT)
    d = read_tyre_data(path)
    # row 3 has FZ = +25 N (SAE: the wheel pulled off the belt): Fz < 0 in ISO-W, left out
    np.testing.assert_array_equal(d.lines, [4, 5])
    assert any("left out 1 row(s) out of range (Fz < 0 at line 6)" in n for n in d.notes)
    np.testing.assert_allclose(d.inputs["Fz"], [1000.0, 1010.0])
    np.testing.assert_allclose(d.inputs["alpha"], [4.0 * DEG, -4.0 * DEG])      # alpha = -SA
    np.testing.assert_allclose(d.inputs["gamma"], [1.0 * DEG, -1.0 * DEG])      # gamma = IA
    np.testing.assert_allclose(d.inputs["kappa"], [0.0, -0.02])                  # kappa = SR
    np.testing.assert_allclose(d.inputs["vx"], 40.0 / 3.6)
    np.testing.assert_allclose(d.inputs["p"], 83e3)
    np.testing.assert_allclose(d.outputs["Fx"], [-10.0, -12.0])
    np.testing.assert_allclose(d.outputs["Fy"], [-1500.0, 1490.0])               # Fy = -FY
    np.testing.assert_allclose(d.outputs["Mx"], [-12.0, 11.0])
    np.testing.assert_allclose(d.outputs["Mz"], [20.0, -19.0])                   # Mz = -MZ
    # physics: a positive ISO-W slip angle gives a negative Fy and a positive (restoring) Mz in the
    # ISO-W Magic Formula model; the converted rig data must have the same signs
    model = mf61.forces(d.inputs["Fz"], np.zeros(2), d.inputs["alpha"], np.zeros(2), outputs=("Fy", "Mz"))
    np.testing.assert_array_equal(np.sign(model["Fy"]), np.sign(d.outputs["Fy"]))
    np.testing.assert_array_equal(np.sign(model["Mz"]), np.sign(d.outputs["Mz"]))
    assert TTC_SIGNS == {"Fz": -1, "alpha": -1, "gamma": 1, "kappa": 1, "vx": 1, "p": 1, "Fx": 1, "Fy": -1,
                         "Mx": 1, "My": -1, "Mz": -1}


def test_ttc_camber_sign_from_the_tyre_model(tmp_path, mf61):
    """gamma = IA, derived from geometry and mf61_example.tir, not from TTC_SIGNS."""
    g = 3.0 * DEG
    Fz = 4000.0
    # ISO-W (x forward, y left, z up): the inclination rotates the wheel about x; the top of the
    # wheel (+z) goes to R_x(gamma) z = (0, -sin g, cos g): gamma > 0 leans the top to -y, the right
    Rx = np.array([[1.0, 0.0, 0.0], [0.0, math.cos(g), -math.sin(g)], [0.0, math.sin(g), math.cos(g)]])
    top_iso = Rx @ np.array([0.0, 0.0, 1.0])
    assert top_iso[1] < 0.0
    # the .tir's camber stiffness at alpha = 0 (Pacejka 2012, Eq. 4.E30, at p = NOMPRES, lambdas 1)
    tir = read_tir(_resolve("mf61_example.tir"))                   # the file camber.tyre read
    dfz = (Fz - float(tir["FNOMIN"])) / float(tir["FNOMIN"])
    k_gamma = Fz * (float(tir["PKY6"]) + float(tir["PKY7"]) * dfz)
    h = 0.05 * DEG
    slope = (mf61.forces(Fz, 0.0, 0.0, h)["Fy"] - mf61.forces(Fz, 0.0, 0.0, -h)["Fy"]) / (2 * h)
    assert float(slope) == pytest.approx(k_gamma, rel=0.01)       # the evaluator is that coefficient
    assert np.sign(k_gamma) == np.sign(top_iso[1]) == -1.0          # camber thrust towards the lean: to the right
    fy_iso = float(mf61.forces(Fz, 0.0, 0.0, g)["Fy"])
    assert fy_iso < 0.0
    # the same physical state in SAE J670 axes (x forward, y right, z down: ISO-W turned 180 deg about x)
    to_sae = np.diag([1.0, -1.0, -1.0])
    top_sae = to_sae @ top_iso                                     # (0, sin g, -cos g): the top is at -z
    ia = math.degrees(math.atan2(top_sae[1], -top_sae[2]))         # SAE inclination: top to +y (right) positive
    f_sae = to_sae @ np.array([0.0, fy_iso, Fz])                   # force on the tyre
    assert ia == pytest.approx(3.0, rel=1e-12) and f_sae[1] > 0.0 and f_sae[2] < 0.0
    path = tmp_path / "camber.dat"
    path.write_text("Run 5: inclination sweep point\nSA\tIA\tFZ\tFY\tSR\ndeg\tdeg\tN\tN\tnone\n"
                    f"0.0\t{ia!r}\t{float(f_sae[2])!r}\t{float(f_sae[1])!r}\t0.0\n")
    d = read_ttc(path)
    assert d.inputs["gamma"][0] == pytest.approx(g, rel=1e-12)       # IA = +3 deg reads as gamma = +3 deg
    assert d.outputs["Fy"][0] == pytest.approx(fy_iso, rel=1e-12)    # FY (SAE) > 0 is the model's Fy < 0
    assert d.inputs["Fz"][0] == pytest.approx(Fz, rel=1e-12)


@pytest.mark.parametrize("edit, pattern", [
    (lambda t: "\n".join(t.splitlines()[:2] + t.splitlines()[3:]) + "\n",
     r"/hand\.dat:2: no units row after the channel names \(expected units such as s kph deg N \.\.\.\)$"),
    (lambda t: "\n".join(t.splitlines()[:2]) + "\n", r"/hand\.dat:2: no units row after the channel names"),
    (lambda t: t.replace("\tdeg C\n", "\n"), r"hand\.dat:3: units row has 13 entries, the channel row \(line 2\) has 14"),
    (lambda t: t.replace("1500.0", "15OO.0"), r"hand\.dat:4: channel 'FY': '15OO.0' is not a number"),
    (lambda t: t.replace("-10.0\t1500.0", "-10.0"), r"hand\.dat:4: data row has 13 values"),
    (lambda t: t.replace("kPa\tN\tN\tN", "kPa\tN\tN\tkPa"), r"hand\.dat:3: channel 'FZ': unit 'kPa' is Pa, but Fz is in N"),
    (lambda t: t.replace("\tSR\t", "\tSRX\t"), r"hand\.dat: missing channel SR; found: ET, V"),
    (lambda t: t.replace("FY\tFZ", "FY\tFZZ"), r"hand\.dat: no channel-name row"),
])
def test_ttc_bad_files(tmp_path, edit, pattern):
    text = edit(HAND_DAT)
    assert text != HAND_DAT
    path = tmp_path / "hand.dat"
    path.write_text(text)
    with pytest.raises(CamberError) as exc:
        read_tyre_data(path)
    assert __import__("re").search(pattern, one_line(exc)), one_line(exc)


def test_optional_packages_missing(tmp_path, data, monkeypatch):
    write_ttc(tmp_path / "x.mat", data)
    monkeypatch.setitem(sys.modules, "scipy.io", None)
    monkeypatch.setitem(sys.modules, "scipy", None)
    with pytest.raises(CamberError, match=r"x\.mat: reading \.mat files needs scipy: pip install 'camber\[mat\]'"):
        read_tyre_data(tmp_path / "x.mat")
    monkeypatch.setitem(sys.modules, "pandas", None)
    with pytest.raises(CamberError, match=r"needs pandas: pip install 'camber\[pandas\]'"):
        data.to_frame()


# --- fits from the new files ------------------------------------------------------------------------
def test_fit_from_tydex_equals_fit_from_csv(tmp_path, data, capsys):
    csv = write_tyre_data(tmp_path / "lat.csv", data)
    tdx = write_tydex(tmp_path / "lat.tdx", data, units={"alpha": "deg", "gamma": "deg", "p": "kPa"})
    options = dict(model="mf61", mode="fy0", start="mf61_example.tir")
    a = camber.fit(csv, **options)
    b = camber.fit(tdx, **options)
    assert a.stages[0].n_points == b.stages[0].n_points == len(data)
    assert sorted(a.values) == sorted(b.values)
    for k in a.values:
        assert b.values[k] == pytest.approx(a.values[k], rel=1e-7, abs=1e-12), k
    assert b.stages[0].rmse == pytest.approx(a.stages[0].rmse, rel=1e-9)
    # the command line reads the .tdx file the same way
    code = main(["fit", str(tdx), "--model", "mf61", "--mode", "fy0", "--start", "mf61_example.tir",
                 "--out", str(tmp_path / "cli.tir")])
    capsys.readouterr()
    assert code == 0
    fitted = read_tir(tmp_path / "cli.tir")
    for k in ("PCY1", "PDY1", "PKY1", "PEY1"):
        assert float(fitted[k]) == pytest.approx(b.values[k], rel=1e-6), k


def test_ttc_log_with_time_is_split_into_bins_by_fit(tmp_path, data):
    """ET marks a continuous rig log: ``camber.fit`` splits it (and reports the bins), as for a CSV
    with a time column."""
    path = write_ttc(tmp_path / "log.dat", data, time=np.arange(len(data)) * 0.01)
    lines = []
    camber.fit(path, model="polynomial", progress=lines.append)
    assert any(line.startswith("total:") and "bins" in line for line in lines), lines


# --- pandas -------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def pd():
    return pytest.importorskip("pandas")


@pytest.fixture(scope="module")
def frame(pd):
    """Rig-style columns with unit suffixes, a NaN row and an out-of-range row."""
    d = synthetic_data(noise=0.01, loads=(0.6, 1.0, 1.4), cambers_deg=(0.0,), alpha_deg=np.linspace(-12, 12, 13),
                       seed=5)
    df = pd.DataFrame({"Fz_kN": d.inputs["Fz"] / 1e3, "kappa_pct": d.inputs["kappa"] * 100,
                       "alpha_deg": np.degrees(d.inputs["alpha"]), "p_psi": d.inputs["p"] / 6894.757293168361,
                       "vx_kmh": d.inputs["vx"] * 3.6, "Fy": d.outputs["Fy"], "Mz_Nm": d.outputs["Mz"],
                       "temp": 40.0})
    df.loc[4, "Fy"] = np.nan
    df.loc[7, "Fz_kN"] = -1.0
    return df


def test_dataframe_path_equals_csv_path(tmp_path, frame):
    csv = tmp_path / "frame.csv"
    frame.to_csv(csv, index=False)
    a = read_tyre_data(csv)
    b = read_tyre_data(frame)
    for k in a.inputs:
        np.testing.assert_array_equal(a.inputs[k], b.inputs[k])
    assert sorted(a.outputs) == sorted(b.outputs) == ["Fy", "Mz"]
    for k in a.outputs:
        np.testing.assert_array_equal(a.outputs[k], b.outputs[k])
    np.testing.assert_array_equal(a.lines, b.lines)
    assert [n.replace(str(csv), "DataFrame") for n in a.notes] == b.notes
    assert any("lines 6" in n for n in b.notes) and any("Fz < 0 at line 9" in n for n in b.notes)
    # and the fits agree exactly
    fa = camber.fit(csv, model="polynomial")
    fb = camber.fit(frame, model="polynomial")
    assert fa.values == fb.values


def test_to_frame_round_trip(data, pd):
    df = data.to_frame()
    assert list(df.columns) == ["Fz", "kappa", "alpha", "gamma", "vx", "p", "Fx", "Fy", "Mx", "My", "Mz"]
    assert df.index.name == "line"
    np.testing.assert_array_equal(df.index.to_numpy(), data.lines)
    same(data, read_tyre_data(df), rtol=0.0)


def test_dataframe_bad_column_is_one_line(pd):
    df = pd.DataFrame({"Fz_min": [1.0], "kappa": [0.0], "alpha": [0.0], "Fy": [0.0]})
    with pytest.raises(CamberError) as exc:
        read_tyre_data(df)
    assert one_line(exc).startswith("DataFrame:1: column 'Fz_min'")
