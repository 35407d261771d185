"""What a formulation adds to the data rows of a :class:`~optcal.problem.CalibrationProblem`:
the row whitening ``W_i`` (weights, covariances, rotation scale), the bounds of the bounded
formulation, the equality constraints ``C x = 0`` of the constrained one and the Tikhonov scaling
``S_x`` of the regularized and bounded ones (module docstring of :mod:`.calibration`)."""
from __future__ import annotations

import numpy as np

from ..errors import ProblemError, where
from ..measurement_types.registry import measure_type


def measurement_location(ms) -> str:
    """``"measurement file 'x.csv'"`` (or the set's name) for messages."""
    return where("measurement file", ms.source)


def whitening(ms, rows: int, measure: str, rotation_scale: float) -> np.ndarray:
    """Per-pose whitening blocks ``(M, rows, rows)``: ``sqrt(w_i) L_i^{-1}`` with covariances
    ``Sigma_i = L_i L_i^T``, else ``sqrt(w_i) diag(1, 1, 1[, s, s, s])`` with the rotation scale ``s``."""
    m = ms.n_poses
    sw = np.ones(m) if ms.weights is None else np.sqrt(ms.weights)
    if ms.covariances is not None:
        if ms.covariances.shape[1] != rows:
            raise ProblemError(f"{measurement_location(ms)}, field 'covariances': {ms.covariances.shape[1]}x"
                               f"{ms.covariances.shape[1]} blocks, {measure} data needs {rows}x{rows}")
        Linv = np.linalg.inv(np.linalg.cholesky(ms.covariances))
        return Linv * sw[:, None, None]
    diag = measure_type(measure).row_scale(rotation_scale)
    return np.eye(rows)[None] * diag[None, :, None] * sw[:, None, None]


def bounds(formulation, vl) -> tuple[np.ndarray, np.ndarray]:
    """``(lower, upper)`` ``(n_x,)`` of the variables ``vl`` (``+-inf`` where none): the bounded
    formulation's bounds by name (file units), or one bound on every joint error (frames free)."""
    lo, hi = np.full(vl.n, -np.inf), np.full(vl.n, np.inf)
    b = formulation.bounds
    if b is None:
        return lo, hi
    if isinstance(b, dict):
        for name in b:
            if name not in vl.names:
                raise ProblemError(f"formulation bounded, field 'bounds': unknown parameter "
                                   f"'{name}' (known: {', '.join(vl.names)})")
        file_b = np.array([float(b.get(nm, np.inf)) for nm in vl.names])
    else:  # one bound for the robot's error parameters; the frames stay free
        file_b = np.where(vl.frame_mask, np.inf, float(b))
    if np.any(np.isnan(file_b)) or np.any(file_b <= 0):
        bad = vl.names[int(np.argmax(np.isnan(file_b) | (file_b <= 0)))]
        raise ProblemError(f"formulation bounded, field 'bounds', parameter '{bad}': expected a "
                           f"positive bound")
    internal = vl.from_file(file_b)
    return -internal, internal


def equality_constraints(formulation, n_x: int, dropped) -> np.ndarray:
    """``C`` ``(k, n_x)`` of the constrained formulation (``(0, n_x)`` otherwise): the file's
    matrix, or the redundant parameters held at zero (``dropped()``: their indices, computed only
    when needed)."""
    if formulation.kind != "constrained":
        return np.zeros((0, n_x))
    if formulation.constraints is None:
        return np.eye(n_x)[list(dropped())]
    C = np.atleast_2d(np.asarray(formulation.constraints, dtype=float))
    if C.ndim != 2 or C.shape[1] != n_x or not np.all(np.isfinite(C)):
        raise ProblemError(f"formulation constrained, field 'constraints': expected a finite "
                           f"(k, {n_x}) matrix, got shape {C.shape}")
    return C


def regularization_scaling(formulation, vl) -> np.ndarray:
    """Tikhonov scaling ``S_x`` ``(n_x,)``: 1 for lengths, the characteristic length for angles,
    0 for the frames (nuisance parameters), or the formulation's own (by name or a vector)."""
    s = formulation.scaling
    default = np.where(vl.frame_mask, 0.0, np.where(vl.angle_mask, vl.robot.characteristic_length(), 1.0))
    if s is None:
        return default
    if isinstance(s, dict):
        out = default.copy()
        for name, v in s.items():
            if name not in vl.names:
                raise ProblemError(f"formulation {formulation.kind}, field 'scaling': unknown "
                                   f"parameter '{name}'")
            out[vl.index(name)] = float(v)
        return out
    arr = np.asarray(s, dtype=float)
    if arr.shape != (vl.n,) or not np.all(np.isfinite(arr)):
        raise ProblemError(f"formulation {formulation.kind}, field 'scaling': expected "
                           f"{vl.n} finite values")
    return arr


class LeastSquaresRows:
    """The least-squares rows every problem class shares: its data rows (``data_residual``,
    ``data_residual_and_jacobian``, with IRLS ``robust_weights``), then the Tikhonov rows
    ``sqrt(lam) S_x x`` (``lam``, ``regularization_scaling`` ``(n_x,)``) when ``lam > 0``.

    A CSV's :class:`~optcal.problem.CalibrationProblem` and a campaign's
    :class:`~optcal.measures.problem.CampaignProblem` both derive from it.
    """

    @property
    def has_bounds(self) -> bool:
        """Whether any variable has a finite bound (``lower``, ``upper``, ``(n_x,)``)."""
        return bool(np.any(np.isfinite(self.lower)) or np.any(np.isfinite(self.upper)))

    @property
    def has_constraints(self) -> bool:
        """Whether the problem carries equality constraints ``C x = 0`` (``constraint_matrix``)."""
        return self.constraint_matrix.shape[0] > 0

    def residual(self, x, robust_weights=None) -> np.ndarray:
        """Least-squares residual ``(n_rows,)``: data rows, then regularization rows (if lam > 0)."""
        r = self.data_residual(x, robust_weights)
        if self.lam > 0:
            r = np.concatenate([r, np.sqrt(self.lam) * self.regularization_scaling * np.asarray(x)])
        return r

    def residual_and_jacobian(self, x, robust_weights=None):
        """Residual ``(n_rows,)`` and Jacobian ``(n_rows, n_x)`` (module docstring of :mod:`.calibration`).

        Parameters
        ----------
        x : array_like, shape ``(n_x,)``
        robust_weights : array_like, shape ``(M,)``, optional
            IRLS weights ``rw_i`` (:meth:`robust_weights`); pose ``i``'s rows times ``sqrt(rw_i)``.
        """
        return self.with_regularization_rows(*self.data_residual_and_jacobian(x, robust_weights), x)

    def with_regularization_rows(self, r, J, x):
        """Data rows ``r`` ``(k,)``, ``J`` ``(k, n_x)`` with the rows ``sqrt(lam) S_x x`` appended
        when ``lam > 0``, ``(k [+ n_x],)`` and ``(k [+ n_x], n_x)``."""
        if self.lam > 0:
            s = np.sqrt(self.lam) * self.regularization_scaling
            r = np.concatenate([r, s * np.asarray(x)])
            J = np.vstack([J, np.diag(s)])
        return r, J

    def objective(self, x, robust_weights=None) -> float:
        """``1/2 ||r(x)||^2`` (least-squares objective with the given IRLS weights)."""
        r = self.residual(x, robust_weights)
        return 0.5 * float(r @ r)
