"""Benchmark: ``compile_shared`` from the on-disk cache against a cold build (generate C, compile, load).

For the quarter car and the half car: the first ``compile_shared(cm)`` into an empty
``CAMBER_CACHE_DIR`` (C generation and the system compiler: the baseline) and a second call in
the same process, which finds the shared library in the cache and only loads it (camber).  This
replaces the timing the test suite used to assert (``second < first``); the tests check that
the cached library is reused, this script how much it saves.  Ends with one JSON line;
``ratio`` = cold time / cached time (half car).

    python benchmarks/bench_compile_cache.py
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
import time

_OWN_CACHE = None
if "CAMBER_CACHE_DIR" not in os.environ:
    _OWN_CACHE = tempfile.mkdtemp(prefix="camber-bench-cache-")
    os.environ["CAMBER_CACHE_DIR"] = _OWN_CACHE

import camber  # noqa: E402
from camber.codegen.export import compile_shared  # noqa: E402


def main() -> dict:
    rows = {}
    for name in ("quarter_car", "half_car"):
        cm = camber.compiled(name)[0]
        cache = tempfile.mkdtemp(prefix=f"camber-bench-{name}-")
        os.environ["CAMBER_CACHE_DIR"] = cache           # empty: the first call builds
        try:
            t0 = time.perf_counter()
            native = compile_shared(cm)
            cold = time.perf_counter() - t0
            lib = native.info["native"]
            cached = []
            for _ in range(5):
                t0 = time.perf_counter()
                again = compile_shared(cm)
                cached.append(time.perf_counter() - t0)
                assert again.info["native"] == lib
            rows[name] = (cold, min(cached))
        finally:
            shutil.rmtree(cache, ignore_errors=True)
    print(f"{'model':<14}{'cold build [s]':>16}{'from cache [s]':>16}{'ratio':>10}")
    for name, (cold, hit) in rows.items():
        print(f"{name:<14}{cold:>16.3f}{hit:>16.4f}{cold / hit:>10.1f}")
    cold, hit = rows["half_car"]
    result = {"benchmark": "compile_cache", "camber_s": round(hit, 5), "baseline_s": round(cold, 4),
              "ratio": round(cold / hit, 1),
              "quarter_car_cold_s": round(rows["quarter_car"][0], 4),
              "quarter_car_cached_s": round(rows["quarter_car"][1], 5)}
    print(json.dumps(result))
    return result


if __name__ == "__main__":
    try:
        main()
    finally:
        if _OWN_CACHE:
            shutil.rmtree(_OWN_CACHE, ignore_errors=True)
