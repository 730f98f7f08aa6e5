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
    # 3 vehicle, 4 MF tyre, 1 classic tyre, 1 fit figure, 5 kinematics
    assert len(re.findall(r"!\[", report)) == 14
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
