"""Packaging (issue 11): optional extras, the SPDX licence, ``make demo`` without test extras.

References: ``pyproject.toml`` and ``Makefile`` read as data (tomllib), and the library run with
the optional package hidden from ``import``.
"""

from __future__ import annotations

import re
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

from swarmtopo.errors import ParameterError
from swarmtopo.topology import persistent_homology

ROOT = Path(__file__).resolve().parents[2]
PROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())


def _names(reqs):
    return {re.split(r"[<>=\[ ;]", r, maxsplit=1)[0].lower() for r in reqs}


def test_ros_and_gudhi_are_extras_not_core_dependencies():
    core = _names(PROJECT["project"]["dependencies"])
    extras = PROJECT["project"]["optional-dependencies"]
    assert "rosbags" not in core and "gudhi" not in core
    assert _names(extras["ros"]) == {"rosbags"} and _names(extras["gudhi"]) == {"gudhi"}
    test_extra = " ".join(extras["test"])
    assert all(name in test_extra for name in ("ros", "gudhi", "server", "dask", "pytest"))


def test_the_licence_is_an_spdx_string_with_its_file():
    project = PROJECT["project"]
    assert project["license"] == "MIT"
    assert all((ROOT / f).is_file() for f in project["license-files"])
    setuptools = next(r for r in PROJECT["build-system"]["requires"] if r.startswith("setuptools"))
    assert int(re.search(r">=(\d+)", setuptools).group(1)) >= 77  # PEP 639 license strings


def test_make_demo_installs_no_test_extras():
    text = (ROOT / "Makefile").read_text()
    demo_deps = re.search(r"^demo:(.*)$", text, flags=re.M).group(1).split()
    assert demo_deps
    for dep in demo_deps:
        rule = re.search(rf"^{re.escape(dep)}:.*\n((?:\t.*\n)+)", text, flags=re.M)
        recipe = rule.group(1) if rule else ""
        assert "[test]" not in recipe and "pip install" in recipe


def test_the_gudhi_backend_without_gudhi_is_one_clear_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "gudhi", None)  # import gudhi now raises ImportError
    p = np.ones((6, 6))
    p[2:4, 2:4] = 0.0
    with pytest.raises(ParameterError, match=r"swarmtopo\[gudhi\]"):
        persistent_homology(p, backend="gudhi")
    assert persistent_homology(p, backend="cripser").n_obstacles == 1
