"""Pivot consistency, the figure MUKCa reports (Franzese et al., arXiv 2503.12584).

For a campaign of ``pivot`` blocks (the ball seated in sockets) and a robot, every row's tool
point ``p_i = f(q_i)`` should be its socket's centre. The **consistency** of a socket is the mean
distance of its rows' points to their centroid; the **socket distance** is the distance of two
sockets' centroids (against the known length). A calibration is judged on placements it was not
fitted on.

This is MUKCa's own figure: ``evaluate_model``'s ``mean_absolute_error`` in
``calibrate_fk/utils.py`` of platonics-delft/kinematics_calibration (read at commit bc36ad45): per
placement the row-weighted mean, over both sockets, of the distance of each row's forward-kinematics
ball centre to its socket's mean; its ``compute_improved_performance`` prints the plain mean of
that over the placements of the train and of the test set, for the model of IPOPT's iterate 0
(the URDF as given: "nominal") and of its last iterate (no parameter re-fitted on the test data).
It also prints a "percentage of removed error": :func:`removed_percent`.
"""
from __future__ import annotations

import numpy as np

from ..kinematics import kinematics_for
from ..problem.frame_start import kabsch


def socket_points(layout, dp, block) -> np.ndarray:
    """Tool points of a pivot block's rows for the robot with errors ``dp``, ``(M, 3)``."""
    return kinematics_for(layout).positions(block.Q, layout.expand(dp))


def pivot_consistency(layout, dp, campaign) -> dict:
    """Consistency of every pivot block and the distance blocks' residuals, robot length unit.

    Returns
    -------
    dict
        ``{"sockets": {point: mean distance to centroid}, "mean": mean over the sockets' rows,
        "distances": [{"between", "length", "measured", "error"}]}``
    """
    centroids, per, all_d = {}, {}, []
    for b in campaign.blocks:
        if b.type.name != "pivot":
            continue
        P = socket_points(layout, dp, b)
        c = P.mean(axis=0)
        d = np.linalg.norm(P - c, axis=1)
        centroids[b.spec["point"]] = c
        per[b.spec["point"]] = float(d.mean())
        all_d.append(d)
    dist = []
    for b in campaign.blocks:
        if b.type.name == "distance":
            a, c = b.spec["between"]
            m = float(np.linalg.norm(centroids[a] - centroids[c]))
            length = float(b.Y[0, 0])
            dist.append({"between": [a, c], "length": length, "measured": m, "error": m - length})
    return {"sockets": per, "mean": float(np.concatenate(all_d).mean()) if all_d else float("nan"),
            "distances": dist}


def removed_percent(nominal, calibrated) -> float:
    """MUKCa's "percentage of removed error" (``compute_improved_performance`` in
    ``calibrate_fk/utils.py``, platonics-delft/kinematics_calibration @bc36ad45): the mean over
    placements of ``100 (1 - calibrated / nominal)``, not the reduction of the means.

    Parameters
    ----------
    nominal, calibrated : sequence of float, ``(K,)``
        Each placement's consistency (:func:`pivot_consistency` ``"mean"``) for the nominal and
        the calibrated robot.
    """
    nominal, calibrated = np.asarray(nominal, dtype=float), np.asarray(calibrated, dtype=float)
    return float(np.mean(100.0 * (1.0 - calibrated / nominal))) if nominal.size else float("nan")


def aligned_error(A, B, scale: bool = False) -> np.ndarray:
    """Distances of points ``B`` to ``A`` ``(K, 3)`` after the best rigid motion of ``A``
    (Procrustes, SVD; with ``scale`` the best similarity): what a base-frame or length-scale gauge
    leaves of a calibrated robot's error, ``(K,)``."""
    A, B = np.asarray(A, dtype=float), np.asarray(B, dtype=float)
    R, _ = kabsch(A, B)
    a, b0 = (A - A.mean(axis=0)) @ R.T, B.mean(axis=0)
    s = float(np.sum(a * (B - b0)) / np.sum(a * a)) if scale else 1.0
    return np.linalg.norm(s * a + b0 - B, axis=1)
