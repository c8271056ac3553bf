"""Shared fixtures.

``shared/`` (example domains, real maps, the paper) lives beside the repository, not in it: a CI
run is a fresh clone with ``shared/`` next to it. Tests read those files in place and skip
cleanly when the folder is absent.
"""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

import numpy as np
import pytest
import shapely

REPO_ROOT = Path(__file__).resolve().parents[1]
SHARED_DIR = REPO_ROOT.parent / "shared"


def _shared_subdir(*parts: str) -> Path:
    path = SHARED_DIR.joinpath(*parts)
    if not path.exists():
        pytest.skip(f"shared data not available: {path} is missing")
    return path


@pytest.fixture(scope="session")
def shared_dir() -> Path:
    """``shared/`` beside the repository root (skips the test when absent)."""
    return _shared_subdir()


@pytest.fixture(scope="session")
def shared_domains_dir() -> Path:
    """``shared/domains``: example shapes YAML files."""
    return _shared_subdir("domains")


@pytest.fixture(scope="session")
def shared_maps_dir() -> Path:
    """``shared/maps``: real ROS map_server maps."""
    return _shared_subdir("maps")


# Property tests must be reproducible in CI: derandomised examples, no deadline on a shared machine.
from hypothesis import settings as _hyp_settings  # noqa: E402

_hyp_settings.register_profile("swarmtopo", derandomize=True, deadline=None, print_blob=True)
_hyp_settings.load_profile("swarmtopo")


@pytest.fixture
def segment_reference():
    """Independent free-segment test: shapely against every closed obstacle (or non-free pixel)."""
    return _segment_reference


def _segment_reference(domain, a, b):
    lines = shapely.linestrings(np.stack([a, b], axis=1))
    inside = domain.in_box(a[:, 0], a[:, 1]) & domain.in_box(b[:, 0], b[:, 1])
    if domain.raster is not None:
        h = domain.raster.resolution
        ox, oy = domain.raster.origin
        iy, ix = np.nonzero(~domain.raster.free)
        blocked = shapely.union_all(shapely.box(ox + ix * h, oy + iy * h, ox + (ix + 1) * h, oy + (iy + 1) * h))
        return inside & ~shapely.intersects(blocked, lines)
    hit = np.zeros(len(a), dtype=bool)
    for o in domain.obstacles:
        if o.kind == "circle":
            hit |= shapely.distance(shapely.points(o.cx, o.cy), lines) <= o.radius
        else:
            hit |= shapely.intersects(o.geometry, lines)
    return inside & ~hit


#: Names of a headless-capable Chromium on PATH, in the order tried.
CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")


@pytest.fixture(scope="session")
def browser_paths() -> tuple[str, str]:
    """``(chromium, chromedriver)`` on PATH for the headless browser tests (skips when absent)."""
    chromium = next((p for p in map(shutil.which, CHROMIUM_NAMES) if p), None)
    driver = shutil.which("chromedriver")
    if chromium is None or driver is None:
        pytest.skip(f"headless browser test needs chromium and chromedriver (found chromium={chromium}, "
                    f"chromedriver={driver}); .ci/run installs them")
    return chromium, driver


@pytest.fixture
def headless_chrome(browser_paths, tmp_path):
    """``open()`` a selenium Chrome driver on a headless Chromium (own profile, browser console logs kept).

    Every driver opened is quit at the end of the test.
    """
    webdriver = pytest.importorskip("selenium.webdriver")
    from selenium.webdriver.chrome.service import Service  # selenium is optional (skipped without it)

    chromium, driver_path = browser_paths
    drivers = []

    def open_driver() -> object:
        opts = webdriver.ChromeOptions()
        opts.binary_location = chromium
        profile = tempfile.mkdtemp(prefix="chromium-profile-", dir=tmp_path)
        for arg in ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                    "--disable-background-networking", "--disable-component-update", "--disable-sync",
                    "--disable-dev-shm-usage", f"--user-data-dir={profile}", "--window-size=1200,900"):
            opts.add_argument(arg)
        opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
        drivers.append(webdriver.Chrome(service=Service(driver_path), options=opts))
        return drivers[-1]

    yield open_driver
    for driver in drivers:
        driver.quit()
