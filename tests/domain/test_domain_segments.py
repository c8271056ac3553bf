"""Exact segment-in-free-space tests (used by the simulator) against shapely references."""

from __future__ import annotations

import numpy as np
import pytest

from swarmtopo.domain import load_domain
from swarmtopo.domain._model import segments_hit_boxes


def _segments(domain, n, length, rng):
    xmin, ymin, xmax, ymax = domain.bounds
    a = np.column_stack([rng.uniform(xmin, xmax, n), rng.uniform(ymin, ymax, n)])
    ang = rng.uniform(-np.pi, np.pi, n)
    b = a + length * np.column_stack([np.cos(ang), np.sin(ang)])
    return a, b


@pytest.mark.parametrize("name", ["square-4", "arena", "large"])
def test_shapes_domains_match_shapely(name, segment_reference):
    d = load_domain(name)
    rng = np.random.default_rng(5)
    for length in (0.02, 0.2, 2.0):
        a, b = _segments(d, 3000, length * max(d.width, d.height) / 2, rng)
        np.testing.assert_array_equal(d.segments_free(a, b), segment_reference(d, a, b))


def test_map_server_domain_matches_shapely_boxes(shared_maps_dir, segment_reference):
    d = load_domain(shared_maps_dir / "movingai-arena.yaml")
    rng = np.random.default_rng(6)
    for length in (0.02, 0.07, 0.3):
        a, b = _segments(d, 3000, length, rng)
        np.testing.assert_array_equal(d.segments_free(a, b), segment_reference(d, a, b))


def test_diagonal_pinch_blocks_and_corner_grazing():
    # two occupied boxes touching at the corner (1, 1): a segment through it is blocked
    a = np.array([[0.5, 1.5], [0.5, 0.5], [0.0, 2.1]])
    b = np.array([[1.5, 0.5], [1.5, 1.5], [2.0, 2.1]])
    hit_low = segments_hit_boxes(a, b, 0.0, 0.0, 1.0, 1.0)
    hit_high = segments_hit_boxes(a, b, 1.0, 1.0, 2.0, 2.0)
    assert list(hit_low) == [True, True, False]
    assert list(hit_high) == [True, True, False]
    # axis-parallel segments (a zero direction component) on and off the box edge
    a = np.array([[0.0, 1.0], [0.0, 1.0000001], [0.5, -1.0]])
    b = np.array([[2.0, 1.0], [2.0, 1.0000001], [0.5, 3.0]])
    assert list(segments_hit_boxes(a, b, 0.2, 0.0, 0.8, 1.0)) == [True, False, True]
