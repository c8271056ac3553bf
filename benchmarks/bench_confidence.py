"""Build time of the trust work (tiles, coverage, bootstrap) against the paper's build, at 200^2.

Not a test: it prints figures. The data is one simulated log of ``square-3`` (50 robots, 160 s)
mapped over the 2 m domain at 0.01 m (200 x 200 cells). Each figure is the best of ``--repeat``
runs after a warm-up (compiled kernels loaded).

- paper build: the probability map (Eq. 2), its persistent homology and the threshold
  segmentation;
- trust work: the per-robot-group score tiles, the coverage map, the barcode with cells, the
  bootstrap over robot groups (``--bootstrap`` resamples, default 50), the hidden-obstacle
  scan (on the free cells of the threshold segmentation) and the feature segmentation with its
  two shapes (keep-out and best estimate) in place of the threshold segmentation;
- the evidence build computes the tiles instead of the probability map (their sum is the score),
  so it costs the paper build minus the probability map plus the trust work; its default kernel
  integrates path segments (wider records than Eq. 2's points);
- the version 0.8 paper build, the build the goal was set against: the same, with the cell
  integrals of version 0.8 (Genz's Gauss-Legendre rule at every corner, ``series_rho = 0``)
  instead of the tetrachoric series, timed in the same process.

Goal (issue 9): the build with its confidence within 3x the build time of the day the goal was
set (the version 0.8 paper build). The ratio against today's faster paper build is printed too.

    .venv/bin/python benchmarks/bench_confidence.py [--bootstrap 50] [--threads 1] [--repeat 2]
"""

from __future__ import annotations

import argparse

import numpy as np
from _timing import time_call  # beside this script

from swarmtopo import probability as prob
from swarmtopo.confidence import ConfidenceParams, bootstrap_features, hidden_obstacles
from swarmtopo.domain import domain_grid, load_domain
from swarmtopo.probability._kernels import SERIES_RHO
from swarmtopo.probability._records import accumulate_score, prepare_records
from swarmtopo.segmentation import segment_features, segment_obstacles
from swarmtopo.swarm import SimulationParams, simulate
from swarmtopo.topology import persistent_homology


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--bootstrap", type=int, default=50, help="bootstrap resamples B (default 50)")
    ap.add_argument("--threads", type=int, default=1, help="threads of the bootstrap (default 1)")
    ap.add_argument("--repeat", type=int, default=2, help="runs per figure, the best is kept (default 2)")
    args = ap.parse_args()

    domain = load_domain("square-3")
    log = simulate(domain, SimulationParams(n_robots=50, duration=160.0), rng=0)
    grid = domain_grid(domain, 0.01)
    params = ConfidenceParams(n_bootstrap=args.bootstrap)
    r = args.repeat
    # warm-up: load the compiled kernels once
    prob.probability_map(log.mean[:50], log.cov[:50], grid)
    prob.robot_score_tiles(log.mean[:50], log.cov[:50], log.robot[:50], grid)

    def eq2_map(series_rho: float) -> object:
        """probability_map's work (records, score, rescale) with a choice of cell integrals."""
        rec = prepare_records(log.mean, log.cov, grid, support_sigmas=6.0, truncate=True)
        score = np.zeros(grid.shape)
        accumulate_score(rec, np.arange(len(log)), score, series_rho=series_rho)
        return prob.rescale_score(score)

    t = {}
    t["probability map"], pmap = time_call(repeat=r, fn=lambda: prob.probability_map(log.mean, log.cov, grid))
    old_map, (p_old, _) = time_call(repeat=r, fn=lambda: eq2_map(0.0))
    new_map, (p_new, _) = time_call(repeat=r, fn=lambda: eq2_map(SERIES_RHO))
    assert np.allclose(p_old, pmap.p_free, rtol=0, atol=1e-12) and np.array_equal(p_new, pmap.p_free)
    t["persistent homology"], bc = time_call(repeat=r, fn=lambda: persistent_homology(pmap.p_free))
    t["segmentation"], seg = time_call(repeat=r, fn=lambda: segment_obstacles(pmap.p_free, alpha=bc.alpha_opt))
    t["score tiles"], tiles = time_call(repeat=r, fn=lambda: prob.robot_score_tiles(log.mean, log.cov, log.robot, grid))
    score = tiles.total()
    p, scale = prob.rescale_score(score)
    t["coverage"], cov = time_call(repeat=r, fn=lambda: prob.coverage_map(score, log.mean, log.cov, log.robot, log.t, grid))
    t["barcode with cells"], bcl = time_call(repeat=r, fn=lambda: persistent_homology(p, locations=True))
    t["bootstrap"], boot = time_call(repeat=r, fn=lambda: bootstrap_features(
        tiles, p, bcl, sigma_eff_cells=cov.sigma_eff_m / grid.resolution, params=params, n_threads=args.threads))
    t["hidden-obstacle scan"], _ = time_call(repeat=r, fn=lambda: hidden_obstacles(
        score, seg.state == 0, seg.state == 1, resolution=grid.resolution, sigma_eff_m=cov.sigma_eff_m,
        width_m=params.smallest_obstacle_m, scale=float(scale), C=pmap.C, sigma_p=boot.sigma_p, pi_star=boot.pi_star,
        confidence=params.confidence, risk=params.risk))
    # the default kernel integrates path segments: as many records, wider (the path's spread)
    paths = prob.path_segments(log.mean, log.cov, log.robot, log.t, max_gap_s=2.0)

    def features(shape_sigma_m: float | None) -> object:
        """The evidence build's segmentation, with the path segments' blur (and the records' for the estimate)."""
        return segment_features(p, boot.features, score=score, coverage=cov.coverage,
                                sigma_eff_m=prob.blur_sigma(paths.cov, grid.resolution), grid=grid,
                                shape_sigma_m=shape_sigma_m)

    keep_only, _ = time_call(repeat=r, fn=lambda: features(None))
    t["feature segmentation"], _ = time_call(repeat=r, fn=lambda: features(prob.blur_sigma(log.cov, grid.resolution)))
    seg_tiles, _ = time_call(repeat=r, fn=lambda: prob.robot_score_tiles(paths.mean, paths.cov, paths.robot, grid))
    # opt-in (--thinnest-obstacle): the same scan with bars half the width thick, at 8 orientations
    bars, _ = time_call(repeat=r, fn=lambda: hidden_obstacles(
        score, seg.state == 0, seg.state == 1, resolution=grid.resolution, sigma_eff_m=cov.sigma_eff_m,
        width_m=params.smallest_obstacle_m, scale=float(scale), C=pmap.C, sigma_p=boot.sigma_p, pi_star=boot.pi_star,
        confidence=params.confidence, risk=params.risk, thickness_m=0.5 * params.smallest_obstacle_m))

    paper = t["probability map"] + t["persistent homology"] + t["segmentation"]
    paper_08 = paper - new_map + old_map
    trust = (t["score tiles"] + t["coverage"] + t["barcode with cells"] + t["bootstrap"] + t["hidden-obstacle scan"]
             + t["feature segmentation"] - t["segmentation"])
    evidence = paper - t["probability map"] + trust
    default = evidence - t["score tiles"] + seg_tiles
    thin = default - t["hidden-obstacle scan"] + bars
    print(f"square-3, 50 robots x 160 s ({len(log)} records), {grid.shape[0]} x {grid.shape[1]} cells, "
          f"B = {args.bootstrap}, {args.threads} thread(s), best of {r}")
    for name, sec in t.items():
        print(f"  {name:<22s} {sec:8.3f} s")
    print(f"  {'path-segment tiles':<22s} {seg_tiles:8.3f} s  (the default kernel's tiles)")
    print(f"  {'keep-out shapes only':<22s} {keep_only:8.3f} s  (the feature segmentation without the best-estimate "
          f"shapes: those cost {t['feature segmentation'] - keep_only:.3f} s, "
          f"{t['feature segmentation'] / keep_only:.2f}x)")
    print(f"  {'paper build':<22s} {paper:8.3f} s  (probability map + persistent homology + segmentation)")
    print(f"  {'paper build, 0.8':<22s} {paper_08:8.3f} s  (its probability map with the 0.8 cell integrals: "
          f"{old_map:.3f} s against {new_map:.3f} s, {old_map / new_map:.1f}x)")
    print(f"  {'trust work':<22s} {trust:8.3f} s  (tiles + coverage + barcode with cells + bootstrap + scan + the "
          "feature segmentation instead of the threshold one)")
    print(f"  {'evidence build':<22s} {default:8.3f} s  (the default: path-segment tiles instead of the map)")
    print(f"  ratio evidence build / 0.8 paper build: {default / paper_08:.2f}x   (goal: <= 3x)")
    print(f"  ratio evidence build / paper build:     {default / paper:.2f}x   (the paper build got "
          f"{paper_08 / paper:.1f}x faster; the bootstrap is {t['bootstrap'] / default:.0%} of the evidence build)")
    print(f"  with point records (--kernel point): {evidence:.3f} s, {evidence / paper_08:.2f}x the 0.8 paper build")
    print(f"  with the thin-obstacle scan (--thinnest-obstacle {0.5 * params.smallest_obstacle_m:g}): scan {bars:.3f} s, "
          f"evidence build {thin:.3f} s, {thin / paper_08:.2f}x the 0.8 paper build")
    print(f"  sigma_p = {boot.sigma_p:.4f}, pi* = {boot.pi_star:.3f}, {len(boot.features)} H1 features, "
          f"{sum(f.significant for f in boot.features)} significant")


if __name__ == "__main__":
    main()
