"""`camber demo` runs end to end and its report states numbers that match closed forms."""

import re

from camber.cli import main


def test_demo_writes_report_with_figures(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out)]) == 0
    report = (out / "report.md").read_text()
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
    # second run refuses to overwrite, --force allows it
    assert main(["demo", "--out", str(out)]) == 2
    assert "exists" in capsys.readouterr().err
    assert main(["demo", "--out", str(out), "--force"]) == 0


def test_demo_export_section_runs_the_native_build(tmp_path):
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out)]) == 0
    report = (out / "report.md").read_text()
    m = re.search(r"Largest difference from `camber.simulate` on every state: ([\d.e+-]+)\.", report)
    assert m and float(m.group(1)) < 1e-9
    assert (out / "export" / "quarter_car" / "quarter_car_sim").exists()
