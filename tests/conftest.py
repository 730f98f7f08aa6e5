"""Shared test configuration.

* The compile cache goes to a per-session temporary directory (``CAMBER_CACHE_DIR``), so tests
  never read or write the user's ``~/.cache/camber`` and always start from an empty cache.
* matplotlib uses the non-interactive Agg backend.
"""

from __future__ import annotations

import matplotlib
import pytest

matplotlib.use("Agg")


@pytest.fixture(scope="session", autouse=True)
def camber_cache_dir(tmp_path_factory):
    """Point ``CAMBER_CACHE_DIR`` at a fresh session directory (restored afterwards)."""
    path = tmp_path_factory.mktemp("camber-cache")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("CAMBER_CACHE_DIR", str(path))
        yield path
