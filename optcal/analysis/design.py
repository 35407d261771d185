"""Calibration pose selection: choose ``count`` of ``K`` candidate poses to maximise an
observability index (:mod:`optcal.analysis.observability`) of the scaled, reduced
identification Jacobian (the search itself: :mod:`optcal.analysis.design_search`).

Information matrix
    Candidate ``k`` contributes a block ``A_k`` of the scaled Jacobian, shape ``(r, n)``
    (``r = 3`` position rows or 6 pose rows, ``n`` identifiable parameters). A pose set ``S``
    has the information matrix ``M = sum_{k in S} A_k^T A_k = J^T J`` ``(n, n)``, whose
    eigenvalues are the squared singular values of ``J``.

Block updates (matrix determinant lemma, Woodbury / block Sherman-Morrison)
    ``det(M + A^T A) = det(M) det(I_r + A M^-1 A^T)`` and
    ``det(M - A^T A) = det(M) det(I_r - A M^-1 A^T)``, so the log-determinant gain of every
    candidate is an ``r x r`` determinant of ``S_k = A_k M^-1 A_k^T``: ``O(r n^2)`` per
    candidate with ``M^-1`` known, never an ``n x n`` determinant. ``M^-1`` follows a change by
    ``(M + c A^T A)^-1 = M^-1 - M^-1 A^T (c I_r + A M^-1 A^T)^-1 A M^-1`` (``c = +-1``) and is
    recomputed from scratch (Cholesky) after every accepted exchange to keep round-off from
    accumulating. The A-optimality criterion (O5) updates the same way:
    ``tr((M + c A^T A)^-1) = tr(M^-1) - c ||L^-1 A M^-1||_F^2`` with ``I + c S = L L^T``. The
    small ``r x r`` factorisations are vectorized over all candidates.

Algorithms
    * **start**: the sequential D-optimal design (greedy: from ``delta I``, repeatedly add the
      candidate of largest ``log det(I + A M^-1 A^T)``), or a random subset (``start='random'``);
    * **O1, DETMAX** (Mitchell 1974, *Technometrics* 16(2), 203-210): excursions of length
      ``k = 1, 2, ..., max_excursion``: add the ``k`` best candidates one at a time, then remove
      the ``k`` design points whose removal loses least; an excursion is kept only when the
      exact determinant of the new design is larger, after which ``k`` restarts at 1. The
      algorithm stops when no excursion up to ``max_excursion`` improves the design;
    * **O2..O5, exchange**: the same excursions with the index itself as the criterion (O5 by
      the trace update above; O2/O3/O4 from the eigenvalues of ``M +- A^T A``, batched, the best
      addition found by an exact branch and bound on interlacing bounds,
      :meth:`_BoundedCriterion.best_add`);
    * **random**: a uniformly random subset of the candidates (the baseline).

    Every accepted step strictly increases the criterion; :attr:`PoseSelection.trajectory`
    records the index after the start and after each accepted exchange. All randomness comes
    from ``numpy.random.SeedSequence(seed)`` streams: a seed gives the same poses every time.

Candidates
    Uniform within the joint limits (:func:`optcal.kinematics.sampling.uniform_poses`) or a
    user pose file (:mod:`optcal.data.poses_csv`), optionally filtered by a joint margin, the
    reach (distance of the tool point from the robot base origin) and a workspace box
    (:func:`filter_poses`).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..checks import integer
from ..errors import ProblemError, where
from ..kinematics import rows_per_pose
from ..kinematics.sampling import uniform_poses
from ..kinematics.vectorized import fk
from ..model.layout import ParameterLayout, kinematic_vector
from ..model.robot import Robot
from .design_search import select_from_blocks
from .observability import (INDEX_NAMES, ObservabilityIndices, check_index_name, observability_indices,
                            reduced_layout, scaled_blocks)

WHAT = "pose design"
# ---- candidates ----------------------------------------------------------------------------
def filter_poses(robot: Robot, Q, *, margin: float = 0.0, reach=None, box=None) -> np.ndarray:
    """Which poses pass the filters, shape ``(M,)`` of bool.

    Parameters
    ----------
    robot : Robot
    Q : array_like, shape ``(M, n_joints)``
        Joint values, internal units.
    margin : float
        Fraction of each joint range to keep clear at both ends (``0 <= margin < 0.5``).
    reach : (float, float), optional
        ``(r_min, r_max)``: distance of the nominal tool point from the robot base origin
        (``robot.base.xyz``, origin of the measurement frame without a base), length unit.
    box : (sequence of 3, sequence of 3), optional
        ``(lower, upper)`` corners of a workspace box for the tool point in the measurement
        frame, length unit.
    """
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    check_filters(margin, reach, box)
    lim = robot.joint_limits()
    span = lim[:, 1] - lim[:, 0]
    ok = np.all((Q >= lim[:, 0] + margin * span) & (Q <= lim[:, 1] - margin * span), axis=1)
    if reach is None and box is None:
        return ok
    p_tool = fk(robot, Q, kinematic_vector(robot))[:, :3, 3]
    if reach is not None:
        origin = np.asarray(robot.base.xyz if robot.base is not None else (0.0, 0.0, 0.0))
        dist = np.linalg.norm(p_tool - origin, axis=1)
        ok &= (dist >= reach[0]) & (dist <= reach[1])
    if box is not None:
        lo, hi = np.asarray(box[0], dtype=float), np.asarray(box[1], dtype=float)
        ok &= np.all((p_tool >= lo) & (p_tool <= hi), axis=1)
    return ok


def check_filters(margin: float, reach, box) -> None:
    """Raise :class:`ProblemError` (one line) for a margin, reach or box that cannot be used."""
    if not (np.isfinite(margin) and 0.0 <= margin < 0.5):
        raise ProblemError(f"{WHAT}, field 'margin': expected 0 <= margin < 0.5, got {margin!r}")
    if reach is not None:
        lo, hi = (float(v) for v in reach)
        if not (np.isfinite(lo) and np.isfinite(hi) and 0.0 <= lo <= hi):
            raise ProblemError(f"{WHAT}, field 'reach': expected 0 <= min <= max, got [{lo:g}, {hi:g}]")
    if box is not None:
        lo, hi = np.asarray(box[0], dtype=float), np.asarray(box[1], dtype=float)
        if lo.shape != (3,) or hi.shape != (3,) or not np.all(np.isfinite(lo) & np.isfinite(hi) & (lo <= hi)):
            raise ProblemError(f"{WHAT}, field 'box': expected finite corners xmin ymin zmin <= "
                               f"xmax ymax zmax, got {lo.tolist()} {hi.tolist()}")


def candidate_poses(robot: Robot, count: int, seed=0, *, margin: float = 0.0, reach=None, box=None,
                    max_batches: int = 100) -> np.ndarray:
    """``count`` random joint vectors within the limits that pass :func:`filter_poses`.

    Draws batches of :func:`~optcal.kinematics.sampling.uniform_poses` (with the margin) until
    ``count`` poses pass the reach/box filters.

    Returns
    -------
    ndarray, shape ``(count, n_joints)``, internal units.

    Raises
    ------
    ProblemError
        The filters accept too few poses (fewer than ``count`` in ``max_batches`` batches).
    """
    check_filters(margin, reach, box)
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    kept, n_kept, drawn = [], 0, 0
    batch = max(int(count), 1)
    for _ in range(max_batches):
        Q = uniform_poses(robot, batch, rng, margin)
        drawn += batch
        Q = Q[filter_poses(robot, Q, reach=reach, box=box)]
        kept.append(Q)
        n_kept += len(Q)
        if n_kept >= count:
            return np.concatenate(kept)[:count]
    raise ProblemError(f"{WHAT}, field 'candidates': the reach/box filters accepted {n_kept} of "
                       f"{drawn} random poses, fewer than the {count} candidates asked for")


# ---- the design --------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class PoseSelection:
    """Result of :func:`design_poses`.

    Attributes
    ----------
    Q : ndarray, shape ``(count, n_joints)``
        Selected joint values, internal units (candidate order).
    indices : ndarray of int, shape ``(count,)``
        Rows of the candidate set, ascending.
    index : str
        The index optimised.
    method : str
        ``'detmax'``, ``'exchange'``, ``'greedy'`` or ``'random'``.
    observability : ObservabilityIndices
        All indices of the selected set.
    trajectory : ndarray, shape ``(n_exchanges + 1,)``
        ``index`` after the start and after each accepted exchange.
    layout : ParameterLayout
        The identifiable parameters the indices refer to.
    measure : str
    candidates : ndarray, shape ``(K, n_joints)``
        The candidate poses (after the filters), internal units; ``Q == candidates[indices]``.
    blocks : ndarray, shape ``(K, rows, layout.n)`` or None
        The candidates' scaled Jacobian blocks (:func:`optcal.analysis.observability.scaled_blocks`)
        the selection was made on; :func:`random_baseline` draws from them instead of
        evaluating the candidates' Jacobians again. None: evaluated when needed.
    """

    Q: np.ndarray
    indices: np.ndarray
    index: str
    method: str
    observability: ObservabilityIndices
    trajectory: np.ndarray
    layout: ParameterLayout
    measure: str
    candidates: np.ndarray
    blocks: np.ndarray | None = field(default=None, repr=False)

    @property
    def n_candidates(self) -> int:
        return len(self.candidates)

    @property
    def value(self) -> float:
        return self.observability.value(self.index)

    @property
    def n_exchanges(self) -> int:
        return len(self.trajectory) - 1


def _checked_candidates(robot: Robot, candidates) -> np.ndarray:
    """Candidate joint values ``(K, n_joints)``; :class:`ProblemError` for a bad shape, a
    non-finite value or a value outside the limits (named by row and joint, never dropped)."""
    Q = np.atleast_2d(np.asarray(candidates, dtype=float))
    if Q.ndim != 2 or Q.shape[1] != robot.n_joints or len(Q) == 0:
        raise ProblemError(f"{WHAT}, field 'candidates': expected joint values of shape "
                           f"(K, {robot.n_joints}), got {Q.shape}")
    lim = robot.joint_limits()
    bad = ~np.isfinite(Q) | (Q < lim[:, 0]) | (Q > lim[:, 1])
    if bad.any():
        row, joint = (int(v) for v in np.argwhere(bad)[0])
        raise ProblemError(f"{WHAT}, field 'candidates', row {row + 1}, joint {joint + 1}: "
                           f"{float(Q[row, joint])!r} (internal units) is not finite or outside the limits")
    return Q


def check_count(count, n_candidates: int, n_params: int, measure: str) -> int:
    """The pose count as an int; :class:`ProblemError` if it cannot give a full-rank design."""
    count = integer(count, where(WHAT, field="count"), ProblemError, lo=1)
    if count > n_candidates:
        raise ProblemError(f"{WHAT}, field 'count': {count} poses asked for but only {n_candidates} "
                           f"candidates (raise the number of candidates)")
    rows = rows_per_pose(measure)
    if count * rows < n_params:
        raise ProblemError(f"{WHAT}, field 'count': too small for the rank: {count} poses x {rows} "
                           f"{measure} rows = {count * rows} equations < {n_params} identifiable "
                           f"parameters (use at least {-(-n_params // rows)} poses)")
    return count


def design_poses(layout: ParameterLayout, count: int, *, index: str = "O1", measure: str = "position",
                 candidates=10000, seed=0, margin: float = 0.0, reach=None, box=None,
                 method: str = "auto", start: str = "greedy", max_excursion: int = 3) -> PoseSelection:
    """Select ``count`` calibration poses maximising ``index`` for the identifiable parameters.

    Parameters
    ----------
    layout : ParameterLayout
        Parameters under study; only the identifiable ones enter the Jacobian
        (:func:`optcal.analysis.observability.reduced_layout`).
    count : int
    index : {'O1', 'O2', 'O3', 'O4', 'O5'}
    measure : {'position', 'pose'}
    candidates : int or array_like of shape ``(K, n_joints)``
        Number of random candidates (uniform within the limits) or the candidate joint values
        themselves (internal units, e.g. from :func:`optcal.data.poses_csv.read_poses_csv`).
    seed : int
        Seeds the candidates and any random start; the same seed gives the same poses.
    margin, reach, box
        Candidate filters (:func:`filter_poses`).
    method, start, max_excursion
        See :func:`select_from_blocks`.

    Returns
    -------
    PoseSelection
    """
    check_index_name(index, allow_condition=False)
    robot = layout.robot
    cand_rng, select_rng = (np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(2))
    if np.ndim(candidates) == 0:
        n_cand = integer(candidates, where(WHAT, field="candidates"), ProblemError, lo=1)
        Q = candidate_poses(robot, n_cand, cand_rng, margin=margin, reach=reach, box=box)
    else:
        Q = _checked_candidates(robot, candidates)
        Q = Q[filter_poses(robot, Q, margin=margin, reach=reach, box=box)]
    red = reduced_layout(layout, measure)
    count = check_count(count, len(Q), red.n, measure)
    blocks = scaled_blocks(red, Q, measure)
    design, trajectory, ran = select_from_blocks(blocks, count, index, method=method, start=start,
                                                 seed=select_rng, max_excursion=max_excursion)
    B = blocks[design]
    return PoseSelection(Q=Q[design], indices=design, index=index, method=ran,
                         observability=observability_indices(B.reshape(-1, red.n)),
                         trajectory=trajectory, layout=red, measure=measure, candidates=Q, blocks=blocks)


def random_baseline(selection: PoseSelection, n_sets: int = 25, seed=0) -> list[ObservabilityIndices]:
    """Indices of ``n_sets`` random pose sets of the selection's size from its candidates.

    Parameters
    ----------
    selection : PoseSelection
    n_sets : int
    seed : int or numpy.random.Generator

    Returns
    -------
    list of ObservabilityIndices, length ``n_sets`` (same parameters and measure as ``selection``)
    """
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    blocks = selection.blocks
    if blocks is None:
        blocks = scaled_blocks(selection.layout, selection.candidates, selection.measure)
    count = selection.indices.size
    out = []
    for _ in range(int(n_sets)):
        B = blocks[rng.choice(len(blocks), size=count, replace=False)]
        out.append(observability_indices(B.reshape(-1, B.shape[2])))
    return out


def median_indices(sets: list[ObservabilityIndices]) -> dict[str, float]:
    """Median of each index (and the condition number) over pose sets."""
    keys = INDEX_NAMES + ("condition_number",)
    return {k: float(np.median([s.as_dict()[k] for s in sets])) for k in keys}


def compare_pose_sets(layout: ParameterLayout, measure: str = "position", counts=(10, 20, 30),
                      n_candidates: int = 10000, index: str = "O1", seed=0, n_random: int = 25) -> dict:
    """Index values of selected versus random pose sets per pose count (for the pose study).

    One candidate set (``n_candidates`` random poses, ``seed``) is shared by all counts; for each
    count the selected set (:func:`design_poses`) and ``n_random`` random subsets of the same
    candidates are evaluated.

    Returns
    -------
    dict
        ``index``, ``measure``, ``n_candidates``, ``seed``, ``n_random``, ``parameters`` (the
        identifiable names), ``counts`` (list), and per count (lists aligned with ``counts``):
        ``selected`` ``{index name: [...]}``, ``random_median`` ``{index name: [...]}``,
        ``random_fraction_beaten`` (fraction of random sets whose ``index`` is below the
        selected one), ``selected_poses`` (list of ``(count, n_joints)`` arrays, internal units)
        and ``trajectory_length`` (accepted exchanges).
    """
    check_index_name(index, allow_condition=False)
    cand_rng, rand_rng = (np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(2))
    Q = candidate_poses(layout.robot, int(n_candidates), cand_rng)
    red = reduced_layout(layout, measure)
    keys = INDEX_NAMES + ("condition_number",)
    out = {"index": index, "measure": measure, "n_candidates": int(n_candidates), "seed": seed,
           "n_random": int(n_random), "parameters": list(red.names), "counts": [],
           "selected": {k: [] for k in keys}, "random_median": {k: [] for k in keys},
           "random_fraction_beaten": [], "selected_poses": [], "trajectory_length": []}
    for count in counts:
        sel = design_poses(layout, count, index=index, measure=measure, candidates=Q, seed=seed)
        rand = random_baseline(sel, n_random, rand_rng)
        med = median_indices(rand)
        out["counts"].append(int(count))
        for k in keys:
            out["selected"][k].append(sel.observability.as_dict()[k])
            out["random_median"][k].append(med[k])
        out["random_fraction_beaten"].append(float(np.mean([r.value(index) < sel.value for r in rand])))
        out["selected_poses"].append(sel.Q)
        out["trajectory_length"].append(sel.n_exchanges)
    return out
