"""Measurement sets: joint values and measured tool poses, in optcal's internal units.

A :class:`MeasurementSet` is an immutable value (arrays are read-only copies). Units:

* ``q`` ``(M, N)``: joint values, radians (revolute) or the robot's length unit (prismatic);
* ``positions`` ``(M, 3)``: measured tool position in the measurement (base) frame, robot
  length unit;
* ``rotations`` ``(M, 3, 3)`` or None: measured tool orientation ``R_meas`` (rotation matrices);
* ``weights`` ``(M,)`` or None: per-sample weights ``w_i > 0`` (the residual of pose ``i`` is
  multiplied by ``sqrt(w_i)``);
* ``covariances`` ``(M, r, r)`` or None: per-sample measurement covariance, ``r = 3`` for
  position data or ``6`` (position rows then rotation rows, length unit and radians) for pose
  data; the residual of pose ``i`` is whitened by ``L_i^{-1}`` with ``Sigma_i = L_i L_i^T``.

Simulated sets come from :mod:`optcal.data.simulation` (the one measurement simulator).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import DataError, where


def _frozen(a, shape_tail, name, source, allow_none=True):
    """A read-only float copy of ``a`` with shape ``(M, *shape_tail)`` (None in the tail = any)."""
    if a is None:
        if allow_none:
            return None
        raise DataError(f"measurement set '{source}', field '{name}': missing")
    arr = np.array(a, dtype=float, copy=True)
    if arr.ndim != 1 + len(shape_tail) or any(t is not None and s != t for s, t in zip(arr.shape[1:], shape_tail)):
        want = ", ".join(["M"] + ["*" if t is None else str(t) for t in shape_tail])
        raise DataError(f"measurement set '{source}', field '{name}': expected shape ({want}), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise DataError(f"measurement set '{source}', field '{name}': non-finite values")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class MeasurementSet:
    """Joint values and measured tool poses of ``M`` measurements (internal units).

    Attributes
    ----------
    q : ndarray, shape ``(M, N)``
    positions : ndarray, shape ``(M, 3)``
    rotations : ndarray, shape ``(M, 3, 3)``, or None
    weights : ndarray, shape ``(M,)``, or None
    covariances : ndarray, shape ``(M, r, r)`` with ``r`` in {3, 6}, or None
    source : str
        Where the data came from (file path or ``'simulated'``), used in messages.
    """

    q: np.ndarray
    positions: np.ndarray
    rotations: np.ndarray | None = None
    weights: np.ndarray | None = None
    covariances: np.ndarray | None = None
    source: str = "<memory>"

    def __post_init__(self):
        src = self.source
        q = _frozen(self.q, (None,), "q", src, allow_none=False)
        pos = _frozen(self.positions, (3,), "positions", src, allow_none=False)
        rot = _frozen(self.rotations, (3, 3), "rotations", src)
        w = _frozen(self.weights, (), "weights", src)
        cov = _frozen(self.covariances, (None, None), "covariances", src)
        m = q.shape[0]
        for name, arr in (("positions", pos), ("rotations", rot), ("weights", w), ("covariances", cov)):
            if arr is not None and arr.shape[0] != m:
                raise DataError(f"measurement set '{src}', field '{name}': {arr.shape[0]} rows, "
                                f"expected {m} (one per joint vector)")
        if w is not None and np.any(w <= 0):
            raise DataError(f"measurement set '{src}', field 'weights': row {int(np.argmax(w <= 0)) + 1}: "
                            f"expected a positive weight")
        if cov is not None:
            if cov.shape[1] != cov.shape[2] or cov.shape[1] not in (3, 6):
                raise DataError(f"measurement set '{src}', field 'covariances': expected shape "
                                f"(M, 3, 3) or (M, 6, 6), got {cov.shape}")
            try:
                np.linalg.cholesky(cov)
            except np.linalg.LinAlgError:
                raise DataError(f"measurement set '{src}', field 'covariances': not symmetric "
                                f"positive definite") from None
        for name, arr in (("q", q), ("positions", pos), ("rotations", rot), ("weights", w),
                          ("covariances", cov)):
            object.__setattr__(self, name, arr)

    @property
    def n_poses(self) -> int:
        return int(self.q.shape[0])

    @property
    def has_rotations(self) -> bool:
        return self.rotations is not None

    def pose_targets(self) -> np.ndarray:
        """Measured poses in the layout of :meth:`RobotKinematics.residuals` for 'pose' (the
        position type's targets are :attr:`positions`).

        Returns
        -------
        ndarray, shape ``(M, 12)``: position, then ``R_meas`` column-major.
        """
        if self.rotations is None:
            raise DataError(f"measurement set '{self.source}': pose identification needs "
                            f"orientations (rx,ry,rz or qw,qx,qy,qz columns)")
        rot = np.asarray(self.rotations).transpose(0, 2, 1).reshape(-1, 9)  # column-major
        return np.hstack([self.positions, rot])

    def subset(self, index) -> "MeasurementSet":
        """The measurements ``index`` (array of ints or a boolean mask), same source."""
        idx = np.asarray(index)

        def pick(a):
            return None if a is None else np.asarray(a)[idx]

        return MeasurementSet(pick(self.q), pick(self.positions), pick(self.rotations), pick(self.weights),
                              pick(self.covariances), self.source)


def check_pose_count(ms: MeasurementSet, layout, measure: str, needed: int | None = None,
                     what: str | None = None) -> None:
    """DataError naming the measurement file when its poses give fewer equations than unknowns.

    Parameters
    ----------
    ms : MeasurementSet
    layout : ParameterLayout
        The parameters to identify (``layout.n`` of them).
    measure : {'position', 'pose'}
        3 or 6 equations per pose.
    needed : int, optional
        The unknowns the formulation estimates from the data (default ``layout.n``; e.g. the
        identifiable combinations of ``reduced``, the frames of ``regularized``:
        :func:`optcal.analysis.numeric.estimated_unknowns`).
    what : str, optional
        What ``needed`` counts, for the message (default "parameters").
    """
    rows = 3 if measure == "position" else 6
    m = len(ms.q)
    n = layout.n if needed is None else int(needed)
    if m * rows < n:
        raise DataError(f"{where('measurement file', ms.source)}: {m} poses x {rows} {measure} rows = "
                        f"{m * rows} equations < {n} {what or 'parameters'} of robot file "
                        f"'{layout.robot.source}' (use at least {-(-n // rows)} poses)")
