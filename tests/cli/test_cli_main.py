"""The parser and main(): choices from the parameter classes, error mapping, ``python -m swarmtopo``."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

import swarmtopo.cli.presets
from swarmtopo.cli import build_parser, main
from swarmtopo.confidence import ConfidenceParams
from swarmtopo.errors import ParameterError
from swarmtopo.gvd import GvdParams
from swarmtopo.pipeline import BuildParams
from swarmtopo.probability import ProbabilityParams
from swarmtopo.swarm import SimulationParams
from swarmtopo.topology import TopologyParams


def _subparser(name):
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    return sub.choices[name]


def _action(parser, flag):
    return next(a for a in parser._actions if flag in a.option_strings)


@pytest.mark.parametrize("command", ["build", "run"])
def test_build_choices_and_defaults_come_from_the_parameter_classes(command):
    p = _subparser(command)
    assert tuple(_action(p, "--rescale").choices) == ProbabilityParams.RESCALES
    assert _action(p, "--rescale").default == ProbabilityParams().rescale
    assert _action(p, "--quantile").default == ProbabilityParams().quantile
    assert tuple(_action(p, "--gvd-method").choices) == GvdParams.METHODS
    assert _action(p, "--gvd-method").default == GvdParams().method
    assert tuple(_action(p, "--ph-backend").choices) == TopologyParams.BACKENDS
    assert _action(p, "--ph-backend").default == TopologyParams().backend
    assert tuple(_action(p, "--score").choices) == BuildParams.SCORES == ("evidence", "paper")
    assert _action(p, "--score").default == BuildParams().score == "evidence"
    assert _action(p, "--confidence").default == ConfidenceParams().confidence
    assert _action(p, "--bootstrap").default == ConfidenceParams().n_bootstrap


@pytest.mark.parametrize("command", ["simulate", "run"])
def test_simulation_help_shows_the_simulation_defaults(command):
    p = _subparser(command)
    defaults = SimulationParams()
    for flag, field in (("--robots", "n_robots"), ("--duration", "duration"), ("--p-turn", "p_turn"),
                        ("--motion-noise", "motion_noise"), ("--start-band", "start_band")):
        action = _action(p, flag)
        assert action.default is None  # unset flags keep SimulationParams' own default
        assert f"(default {getattr(defaults, field)})" in action.help


def test_build_flags_reach_the_summary(tmp_path):
    out = tmp_path / "out"
    flags = ["--resolution", "0.05", "--rescale", "max", "--quantile", "0.9", "--no-truncate",
             "--gvd-method", "literal", "--ph-backend", "gudhi", "--confidence", "0.8", "--bootstrap", "6",
             "--thinnest-obstacle", "0.12",
             "--kernel", "segment", "--segment-max-gap", "1.5"]
    assert main(["run", "square-1", "-o", str(out), "--robots", "6", "--duration", "5", *flags,
                 "--no-figures", "--no-evaluate"]) == 0
    params = json.loads((out / "summary.json").read_text())["parameters"]
    expected = BuildParams(0.05, ProbabilityParams(rescale="max", quantile=0.9, truncate=False, kernel="segment",
                                                   segment_max_gap_s=1.5),
                           TopologyParams(backend="gudhi"), GvdParams(method="literal"), "evidence",
                           ConfidenceParams(n_bootstrap=6, confidence=0.8, thinnest_obstacle_m=0.12))
    assert params == expected.flat()
    assert list(params) == ["resolution", "rescale", "quantile", "C", "support_sigmas", "truncate",
                            "kernel", "segment_max_gap", "delta_min", "delta_max", "gvd_method", "roadmap",
                            "robot_radius", "min_obstacle_area",
                            "ph_backend", "score", "n_bootstrap", "confidence", "confidence_level", "bootstrap_seed",
                            "smallest_obstacle", "roadmap_risk", "thinnest_obstacle"]


def test_an_invalid_quantile_is_one_line_and_status_2(tmp_path, capsys):
    assert main(["run", "square-1", "-o", str(tmp_path / "o"), "--quantile", "1.5"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "quantile" in err and "1.5" in err
    assert not (tmp_path / "o").exists()  # refused before simulating


# --------------------------------------------------------------------------- BuildParams


def test_flat_parameters_round_trip():
    flat = {"resolution": 0.02, "rescale": "max", "quantile": 0.8, "C": 2.0, "support_sigmas": 5.0, "truncate": False,
            "kernel": None, "segment_max_gap": 1.5, "delta_min": 0.2, "delta_max": 0.8, "gvd_method": "literal",
            "roadmap": "gvd", "robot_radius": 0.15,
            "min_obstacle_area": 0.01, "ph_backend": "gudhi", "score": "paper",
            "n_bootstrap": 9, "confidence": 0.95, "confidence_level": 0.9, "bootstrap_seed": 2,
            "smallest_obstacle": 0.2, "roadmap_risk": 0.05, "thinnest_obstacle": 0.1}
    p = BuildParams.from_flat(flat)
    assert p.flat() == flat
    assert (p.probability.C, p.topology.delta_min, p.topology.backend, p.gvd.method) == (2.0, 0.2, "gudhi", "literal")
    assert BuildParams.from_flat({}) == BuildParams()


@pytest.mark.parametrize(("flat", "needles"), [
    ({"colour": "red"}, ["colour", "unknown"]),
    ({"gvd_method": "fast"}, ["gvd_method", "fast"]),
    ({"ph_backend": "mine"}, ["ph_backend", "mine"]),
    ({"rescale": "cubic"}, ["rescale", "cubic"]),
    ({"quantile": 0}, ["quantile"]),
    ({"delta_min": 0.9, "delta_max": 0.1}, ["delta"]),
    ({"resolution": -1.0}, ["resolution", "positive"]),
    ({"resolution": "fine"}, ["resolution"]),
    ({"score": "bayes"}, ["score", "bayes"]),
    ({"n_bootstrap": 1.5}, ["n_bootstrap", "1.5"]),
    ({"confidence": 0}, ["confidence", "(0, 1]"]),
    ({"confidence_level": 0}, ["confidence_level", "(0, 1)"]),
    ({"bootstrap_seed": -1}, ["bootstrap_seed", "-1"]),
])
def test_bad_flat_parameters_name_their_key(flat, needles):
    with pytest.raises(ParameterError) as info:
        BuildParams.from_flat(flat)
    for needle in needles:
        assert needle in str(info.value)


def test_stage_fields_must_be_their_parameter_classes():
    with pytest.raises(ParameterError, match="probability"):
        BuildParams(probability={"rescale": "max"})  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="confidence: expected a ConfidenceParams"):
        BuildParams(confidence={"n_bootstrap": 5})  # type: ignore[arg-type]


# --------------------------------------------------------------------------- exit codes


def test_a_broken_pipe_exits_quietly(monkeypatch, capsys):
    def write_to_a_closed_pipe(args):
        raise BrokenPipeError(32, "Broken pipe")

    monkeypatch.setattr(swarmtopo.cli.presets, "run", write_to_a_closed_pipe)
    assert main(["presets"]) == 1
    assert capsys.readouterr().err == ""


def test_a_closed_stdout_pipe_gives_no_traceback():
    proc = subprocess.Popen([sys.executable, "-m", "swarmtopo", "presets"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, env={**os.environ, "PYTHONWARNINGS": "ignore"})
    proc.stdout.close()  # the reader goes away before the command writes
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 1 and err == b""


def test_python_dash_m_swarmtopo_cli_still_works():
    proc = subprocess.run([sys.executable, "-m", "swarmtopo.cli", "--version"], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0 and proc.stdout.startswith("swarmtopo ")
