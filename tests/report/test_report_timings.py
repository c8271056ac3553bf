"""The report's timings leave out numba's compile time and say so (issue 11)."""

from __future__ import annotations

from swarmtopo.report._html import parameters_section


def _summary(**extra):
    return {"parameters": {}, "grid": {}, "timings_s": {"probability_map": 0.75, "wave_propagation": 0.02}, **extra}


def test_the_timings_table_shows_the_stage_times_and_the_compile_time_apart():
    text = parameters_section(_summary(compile_s=26.48))
    assert "probability_map" in text and "0.75" in text
    assert "without numba's compile time (26.5 s on this run" in text
    assert "26.48" not in text.split("Timings")[1].split("</table>")[0]  # not a row of the stage table


def test_a_warm_run_says_there_was_no_compile_time():
    assert "none on this run" in parameters_section(_summary(compile_s=0.01))


def test_an_old_summary_without_compile_time_has_no_note():
    assert "compile time" not in parameters_section(_summary())
