"""Shared fixtures.

``shared/`` (example domains, real maps, the paper) lives beside the repository, not in it: a CI
run is a fresh clone with ``shared/`` next to it. Tests read those files in place and skip
cleanly when the folder is absent.
"""

from __future__ import annotations

from pathlib import Path

import pytest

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
