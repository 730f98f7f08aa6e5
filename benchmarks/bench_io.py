"""read_table (and read_tyre_data) against numpy.loadtxt on the same CSV file, in one process.

The file: 2 x 10^5 rows x 12 columns of tyre data (unit suffixes on four of them), written once to
a temporary directory.  camber parses it in one NumPy call when every row is good (the common
case) and also converts units, checks every suffix and records line numbers; the row-by-row reader
runs only when a file has bad rows (timed too, on the same file with one bad line).
Prints a table and ends with one line of JSON; ``ratio`` = baseline / camber (above 1: camber faster).
"""

from __future__ import annotations

import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from camber.io.table import read_table
from camber.io.tyre_data import read_tyre_data

ROWS = int(sys.argv[1]) if len(sys.argv) > 1 else 200_000
HEADER = ["Fz_kN", "kappa", "alpha_deg", "gamma_deg", "vx_kmh", "p_kPa", "Fx", "Fy", "Mx", "My", "Mz", "t"]


def best(fn, repeat: int = 3) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    rng = np.random.default_rng(0)
    data = rng.normal(size=(ROWS, len(HEADER)))
    data[:, 0] = rng.uniform(1, 8, ROWS)
    with tempfile.TemporaryDirectory() as tmp:
        good = Path(tmp) / "good.csv"
        with open(good, "w", encoding="utf-8", newline="") as fh:
            fh.write(",".join(HEADER) + "\n")
            np.savetxt(fh, data, delimiter=",", fmt="%.10g")
        bad = Path(tmp) / "bad.csv"
        text = good.read_text(encoding="utf-8").splitlines(keepends=True)
        text[ROWS // 2] = "1,2,x" + ",0" * (len(HEADER) - 3) + "\n"
        bad.write_text("".join(text), encoding="utf-8")

        base = cam = tyre = float("inf")
        for _ in range(3):        # interleaved, best of three: a busy machine slows all alike
            base = min(base, best(lambda: np.loadtxt(good, delimiter=",", skiprows=1), 1))
            cam = min(cam, best(lambda: read_table(good), 1))
            tyre = min(tyre, best(lambda: read_tyre_data(good), 1))
        slow = best(lambda: read_table(bad), repeat=1)
        t = read_table(good)
        ref = np.loadtxt(good, delimiter=",", skiprows=1)
        err = float(np.max(np.abs(t["Fz"] - ref[:, 0] * 1e3)))
    cells = ROWS * len(HEADER)
    print(f"{ROWS} rows x {len(HEADER)} columns ({cells / 1e6:.1f} M cells)")
    print(f"{'numpy.loadtxt (baseline)':32s} {base:8.3f} s")
    print(f"{'camber read_table (all good)':32s} {cam:8.3f} s   ratio {base / cam:5.2f}")
    print(f"{'camber read_tyre_data':32s} {tyre:8.3f} s")
    print(f"{'camber read_table (1 bad row)':32s} {slow:8.3f} s   (row-by-row fallback)")
    print(f"max |Fz - loadtxt * 1000| = {err:.3g} N")
    print(json.dumps({"benchmark": "read_table", "rows": ROWS, "columns": len(HEADER), "camber_s": round(cam, 4),
                      "baseline_s": round(base, 4), "ratio": round(base / cam, 3),
                      "read_tyre_data_s": round(tyre, 4), "fallback_s": round(slow, 4), "max_abs_err_N": err}))


if __name__ == "__main__":
    main()
