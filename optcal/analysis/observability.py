"""Observability indices of the scaled, reduced identification Jacobian.

For a pose set the identification Jacobian (paper eq. 35) is stacked pose by pose,
``J = [J(q_1); ...; J(q_M)]``, shape ``(m, n)`` with ``m = M * rows`` (rows = 3 for position,
6 for pose measurements), restricted to the identifiable (reduced) parameters
(:func:`optcal.analysis.numeric.identifiability`, ``.reduced_layout``) and scaled by
:func:`optcal.kinematics.scaled_jacobian` (length columns times 1, angle columns times ``1/L``,
rotation rows times ``L``; ``L = robot.characteristic_length()``). With its singular values
``s_1 >= ... >= s_n`` the indices are (definitions and references in ``docs/observability.md``):

====  ======================================  ============================================
O1    ``(s_1 s_2 ... s_n)^(1/n) / sqrt(m)``   Borm & Menq 1991 (D-optimality)
O2    ``s_n / s_1``                           Driels & Pathre 1990 (inverse condition number)
O3    ``s_n``                                 Nahvi, Hollerbach & Hayward 1994 (E-optimality)
O4    ``s_n^2 / s_1``                         Nahvi & Hollerbach 1996 (noise amplification)
O5    ``1 / sum_i s_i^-2``                    Sun & Hollerbach 2008 (A-optimality,
                                              ``1 / trace((J^T J)^-1)``)
====  ======================================  ============================================

and the condition number ``s_1 / s_n``. Larger is better for O1..O5. A rank-deficient ``J``
(``s_n <= rtol * s_1`` with the rank tolerance of the redundancy analysis,
:data:`optcal.analysis.numeric.DEFAULT_RTOL` = 1e-9) has O1..O5 = 0 and condition number ``inf``.

The same indices are functions of the eigenvalues ``lambda_i = s_i^2`` of the information
matrix ``J^T J``; :func:`index_from_eigenvalues` evaluates them that way (used by the pose
selection in :mod:`optcal.analysis.design`, which updates ``J^T J`` block by block).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..checks import choice
from ..errors import ProblemError
from ..kinematics import MEASURES, rows_per_pose, scaled_jacobian
from ..kinematics.vectorized import fk_and_jacobian
from ..measurement_types.registry import rotation_rows
from ..model.layout import ParameterLayout
from .numeric import DEFAULT_RTOL, identifiability

INDEX_NAMES = ("O1", "O2", "O3", "O4", "O5")
"""The five observability indices, in the numbering of Joubair & Bonev 2013."""

REFERENCES = {
    "O1": "Borm & Menq 1991",
    "O2": "Driels & Pathre 1990",
    "O3": "Nahvi, Hollerbach & Hayward 1994",
    "O4": "Nahvi & Hollerbach 1996",
    "O5": "Sun & Hollerbach 2008",
}


@dataclass(frozen=True, eq=False)
class ObservabilityIndices:
    """Observability indices of one (scaled, reduced) identification Jacobian.

    Attributes
    ----------
    O1, O2, O3, O4, O5 : float
        See the module docstring; 0 for a rank-deficient Jacobian.
    condition_number : float
        ``s_1 / s_n`` (``inf`` when ``s_n = 0``).
    singular_values : ndarray, shape ``(n,)``
        Descending.
    m : int
        Number of rows of the Jacobian (equations).
    """

    O1: float
    O2: float
    O3: float
    O4: float
    O5: float
    condition_number: float
    singular_values: np.ndarray
    m: int

    @property
    def n(self) -> int:
        return int(self.singular_values.size)

    def value(self, name: str) -> float:
        """The index ``name`` (``'O1'`` .. ``'O5'`` or ``'condition_number'``)."""
        check_index_name(name)
        return float(getattr(self, name))

    def as_dict(self) -> dict[str, float]:
        """``{'O1': ..., ..., 'O5': ..., 'condition_number': ...}`` (plain floats)."""
        out = {k: float(getattr(self, k)) for k in INDEX_NAMES}
        out["condition_number"] = float(self.condition_number)
        return out


def check_index_name(name: str, allow_condition: bool = True) -> str:
    """Return ``name`` if it is a known index, else raise :class:`ProblemError` (one line)."""
    known = INDEX_NAMES + (("condition_number",) if allow_condition else ())
    return choice(name, "observability index", ProblemError, known)


def indices_from_singular_values(s, m: int) -> ObservabilityIndices:
    """All indices from the singular values of an ``(m, n)`` Jacobian.

    Parameters
    ----------
    s : array_like, shape ``(n,)``
        Singular values (any order; negative round-off is treated as 0). Values
        ``<= DEFAULT_RTOL * s_1`` count as zero (rank deficient).
    m : int
        Number of rows of the Jacobian (the ``sqrt(m)`` of O1).

    Returns
    -------
    ObservabilityIndices
    """
    s = np.sort(np.clip(np.asarray(s, dtype=float).ravel(), 0.0, None))[::-1]
    if s.size == 0:
        raise ValueError("no singular values")
    s1, sn = float(s[0]), float(s[-1])
    if sn <= DEFAULT_RTOL * s1 or s1 == 0.0:
        return ObservabilityIndices(0.0, 0.0, 0.0, 0.0, 0.0, float("inf"), s, int(m))
    o1 = float(np.exp(np.mean(np.log(s))) / np.sqrt(m))  # geometric mean via logs: no overflow
    o5 = float(1.0 / np.sum(1.0 / s ** 2))
    return ObservabilityIndices(o1, sn / s1, sn, sn * sn / s1, o5, s1 / sn, s, int(m))


def observability_indices(J) -> ObservabilityIndices:
    """All indices of a Jacobian ``J`` of shape ``(m, n)``, ``m >= n`` (already scaled/reduced).

    Returns
    -------
    ObservabilityIndices
    """
    J = np.asarray(J, dtype=float)
    if J.ndim != 2 or J.shape[0] < J.shape[1] or J.shape[1] == 0:
        raise ValueError(f"expected a Jacobian of shape (m, n) with m >= n >= 1, got {J.shape}")
    return indices_from_singular_values(np.linalg.svd(J, compute_uv=False), J.shape[0])


def index_from_eigenvalues(name: str, lam, m: int | None = None) -> np.ndarray:
    """One index from eigenvalues of information matrices ``J^T J``, batched.

    Parameters
    ----------
    name : {'O1', 'O2', 'O3', 'O4', 'O5'}
    lam : array_like, shape ``(..., n)``
        Eigenvalues ``lambda_i = s_i^2`` (any order along the last axis).
    m : int, optional
        Rows of the Jacobian; needed for O1 only.

    Returns
    -------
    ndarray, shape ``(...)``
        The index; 0 where ``lambda_min <= DEFAULT_RTOL^2 lambda_max`` (rank deficient, as in
        :func:`indices_from_singular_values`).
    """
    lam = np.clip(np.asarray(lam, dtype=float), 0.0, None)
    lo, hi = lam.min(axis=-1), lam.max(axis=-1)
    ok = (lo > DEFAULT_RTOL ** 2 * hi) & (hi > 0.0)
    safe = np.where(ok[..., None], lam, 1.0)
    lo_s, hi_s = np.where(ok, lo, 1.0), np.where(ok, hi, 1.0)
    if name == "O1":
        if m is None:
            raise ValueError("O1 needs the number of rows m")
        val = np.exp(0.5 * np.mean(np.log(safe), axis=-1)) / np.sqrt(m)
    elif name == "O2":
        val = np.sqrt(lo_s / hi_s)
    elif name == "O3":
        val = np.sqrt(lo_s)
    elif name == "O4":
        val = lo_s / np.sqrt(hi_s)
    elif name == "O5":
        val = 1.0 / np.sum(1.0 / safe, axis=-1)
    else:
        check_index_name(name, allow_condition=False)
    return np.where(ok, val, 0.0)


# ---- Jacobian blocks ---------------------------------------------------------------------
@lru_cache(maxsize=32)
def reduced_layout(layout: ParameterLayout, measure: str = "position") -> ParameterLayout:
    """The identifiable parameters of ``layout`` for ``measure`` (cached).

    :func:`optcal.analysis.numeric.identifiability` on its default random poses
    (``.reduced_layout``); the redundancy is structural, so it does not depend on the pose set
    a design later picks.
    """
    return identifiability(layout, measure).reduced_layout


def scaled_blocks(layout: ParameterLayout, Q, measure: str = "position") -> np.ndarray:
    """Per-pose blocks of the scaled identification Jacobian, one vectorized call.

    Uses the numpy closed form :func:`optcal.kinematics.vectorized.fk_and_jacobian` at the
    nominal parameters and :func:`optcal.kinematics.scaled_jacobian`.

    Parameters
    ----------
    layout : ParameterLayout
        Columns (pass a reduced layout for the identifiable set).
    Q : array_like, shape ``(M, n_joints)``
        Joint values, internal units.
    measure : {'position', 'pose'}

    Returns
    -------
    ndarray, shape ``(M, rows, n)``
        ``rows = 3`` (position) or 6 (pose); stacking the blocks gives ``J`` ``(M*rows, n)``.
    """
    if measure not in MEASURES:
        raise ProblemError(f"measure {measure!r}: expected 'position' or 'pose'")
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    _, J = fk_and_jacobian(layout.robot, Q, layout.nominal_kinematic, columns=layout.columns,
                           position_only=not rotation_rows(measure))
    rows = rows_per_pose(measure)
    return scaled_jacobian(J.reshape(-1, layout.n), layout, measure).reshape(len(Q), rows, layout.n)


def pose_set_observability(layout: ParameterLayout, Q, measure: str = "position",
                           reduce: bool = True) -> ObservabilityIndices:
    """Observability indices of a pose set.

    Parameters
    ----------
    layout : ParameterLayout
        Parameters under study; with ``reduce`` only its identifiable ones are used
        (:func:`reduced_layout`).
    Q : array_like, shape ``(M, n_joints)``
        Joint values, internal units.
    measure : {'position', 'pose'}
    reduce : bool
        Restrict to the identifiable parameters first (default). Without it a layout with
        redundant parameters gives O1..O5 = 0.

    Returns
    -------
    ObservabilityIndices

    Raises
    ------
    ProblemError
        Fewer equations than parameters (``M * rows < n``).
    """
    lay = reduced_layout(layout, measure) if reduce else layout
    blocks = scaled_blocks(lay, Q, measure)
    m = blocks.shape[0] * blocks.shape[1]
    if m < lay.n:
        raise ProblemError(f"pose set: {blocks.shape[0]} poses x {blocks.shape[1]} {measure} rows = "
                           f"{m} equations < {lay.n} identifiable parameters")
    return observability_indices(blocks.reshape(m, lay.n))
