"""Confidence of the map: a bootstrap over robots, the count's distribution and the verdict.

This layer sits between the segmentation and the AGVD. It answers issue 9's question "how sure is
the map, and what data would make it surer?":

1. :func:`bootstrap_features` resamples the robot groups of the per-group score tiles
   (:func:`~swarmtopo.probability.robot_score_tiles`) ``B`` times (multinomial weights, fixed
   seed), rescales each resample as the build did and computes its located barcode. It gives
   ``sigma_p`` (the spread of ``p_free`` over free cells), the significance threshold
   ``pi* = z sqrt(2) sigma_p``, and for each H1 feature ``f`` the spread ``tau_f`` of its
   persistence and ``q_f = Phi((persistence_f - pi*) / tau_f)``, the probability that it is a
   real obstacle. The bootstrap serves only for spreads (resample counts are biased upward).
2. :func:`count_distribution`: the count ``K`` of real obstacles among independent features is
   Poisson-binomial in the ``q_f`` (exact dynamic programming).
3. :func:`verdict`: with the counted obstacles and the other candidates
   (:func:`evidence_from_segmentation`) and the unknown regions of the three-state map (from
   :mod:`swarmtopo.segmentation`), the reported count, its distribution and confidence
   ``P(K = count)``, ``"confident"`` or ``"uncertain"``, the reason and what more data would help.

Modules
-------
``_params`` (:class:`ConfidenceParams`), ``_bootstrap`` (:func:`bootstrap_features`), ``_count``
(:func:`count_distribution`), ``_resolution`` (:func:`detection_power`: would the smallest
obstacle have been counted?), ``_hidden`` (:func:`hidden_obstacles`: where may an uncounted
obstacle hide, so that the roadmap keeps out?), ``_verdict`` (:class:`ObstacleEvidence`, :class:`Verdict`,
:func:`verdict`) and ``_evidence`` (from the segmentation's result to
the verdict's inputs).
"""

from ._bootstrap import Q_MIN, SIGMA_P_NONE, FeatureBootstrap, bootstrap_features, detection_probability
from ._count import count_distribution
from ._evidence import SegmentationLike, evidence_from_maps, evidence_from_segmentation
from ._hidden import HiddenObstacles, dip_ratio, hidden_obstacles
from ._params import ConfidenceParams
from ._resolution import Detection, centre_fraction, counted_chance, detection_power
from ._verdict import (
    DISTRIBUTION_MIN,
    FWHM_PER_SIGMA,
    MIN_UNKNOWN_AREA_M2,
    SIGMA_P_CALIBRATED,
    ObstacleEvidence,
    RegionLike,
    UnknownRegion,
    Verdict,
    verdict,
    where,
)

__all__ = [
    "DISTRIBUTION_MIN",
    "FWHM_PER_SIGMA",
    "MIN_UNKNOWN_AREA_M2",
    "Q_MIN",
    "SIGMA_P_CALIBRATED",
    "SIGMA_P_NONE",
    "ConfidenceParams",
    "Detection",
    "FeatureBootstrap",
    "HiddenObstacles",
    "ObstacleEvidence",
    "RegionLike",
    "SegmentationLike",
    "UnknownRegion",
    "Verdict",
    "bootstrap_features",
    "centre_fraction",
    "count_distribution",
    "counted_chance",
    "detection_power",
    "detection_probability",
    "dip_ratio",
    "evidence_from_maps",
    "evidence_from_segmentation",
    "hidden_obstacles",
    "verdict",
    "where",
]
