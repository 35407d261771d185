"""Covariance of an identification, on what the data determine, for every formulation.

At a solution ``x`` ``(n_x,)`` the estimator of each formulation is, linearized, a linear map of
the whitened data rows ``v`` (``n_data``): ``dx = G v`` with ``J`` the whitened data Jacobian
(:meth:`~optcal.problem.CalibrationProblem.data_blocks`). With ``Sigma_v`` the covariance of the
rows, ``Cov(x) = G Sigma_v G^T`` - the sandwich, which is the classical ``sigma^2 (J^T J)^-1``
when the rows have one variance and ``G`` is the least-squares inverse. Per formulation:

``reduced``
    ``G = (J^T J)^-1 J^T`` (the variables are the identifiable combinations).
``full``
    ``G = J^+`` on the identifiable subspace (paper eq. 35: the redundant directions of ``x``
    are not determined; they get no variance and are named in :attr:`Uncertainty.not_determined`).
``constrained``
    ``x = N z`` on the null space ``N`` of ``C`` (in column-scaled coordinates),
    ``G = N (N^T J^T J N)^+ N^T J^T``.
``regularized``
    Tikhonov: ``G = (J^T J + lam S^2)^-1 J^T``, so ``Cov = H^-1 J^T Sigma_v J H^-1`` with
    ``H = J^T J + lam S^2`` - the spread of the regularized estimate under the noise. Its error
    also has the shrinkage bias ``b = -H^-1 lam S^2 x_true``; with the prior the penalty states,
    ``x_true ~ N(0, s^2 / lam S^-2)`` (``s^2`` the rows' pooled noise variance: ``lam`` is the
    ratio of the noise to the prior variance, as in a MAP fit), ``E[b b^T] = s^2 lam H^-1 S^2 H^-1``
    (:attr:`Uncertainty.bias_cov`), and the mean squared error ``Cov + E[b b^T]``
    (:attr:`Uncertainty.mse`; ``s^2 H^-1``, the posterior covariance, for one noise group) is what
    a predicted error uses (Hastie, Tibshirani & Friedman, "The Elements of Statistical
    Learning", 2nd ed., sections 3.4.1 and 7.3; Rasmussen & Williams, "Gaussian Processes for
    Machine Learning", 2006, section 2.1.1).
``bounded``
    The parameters at an active bound are treated as fixed (no variance, named in
    :attr:`Uncertainty.fixed`); the others as ``regularized`` (``lam`` > 0) or ``full``.

The identifiable subspace is found on the column-scaled (:attr:`column_scales`) stacked factor
``[R B; sqrt(lam) S B]`` (``R`` the blockwise QR factor of ``J``, ``B`` the feasible directions)
by its singular values above ``rtol * s_max`` with the redundancy analysis' ``rtol``, so a
healthy rank-deficient fit has a finite condition number (of the determined part) and no
``nan``. Row noise ``Sigma_v`` is block diagonal per group of rows (:mod:`.row_noise`).

:func:`predicted_position_covariance` propagates ``Cov(x)`` to the tool position at any joints
(base and tool frames included when calibrated) and adds the position noise of one measurement
and an optional model-error variance (docs/uncertainty.md).
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from .backends import make_backend
from .estimator_parts import describe_direction, determined_directions, feasible_basis, sandwich
from .row_noise import group_covariances, group_sigmas, noise_factors, position_noise, row_groups

CORRELATION_LIMIT = 0.9
"""Correlations of identified values above this (in absolute value) are listed by name."""



@dataclass(frozen=True, eq=False)
class Uncertainty:
    """The covariance of a solution and what it rests on.

    Attributes
    ----------
    method : str
        The estimator whose covariance this is (module docstring).
    names : tuple of str
        Variable names, ``(n_x,)``.
    cov : ndarray, shape ``(n_x, n_x)``
        ``Cov(x)``, internal units; zero along directions not determined and fixed variables.
    rank : int
        Dimension of the determined subspace.
    condition_number : float
        ``s_max / s_min`` of the column-scaled estimator on the determined subspace.
    sigma : dict
        Noise per row group (``'position'``: robot length unit; ``'rotation'``: radians;
        ``'whitened'`` for rows whitened by file covariances: the variance factor's root).
    redundancy : dict
        Redundancy numbers ``R_g`` per group.
    source : str
        ``'estimated'`` (variance components), ``'stated'`` or ``'covariances'``.
    not_determined : tuple of str
        Directions the data do not determine, e.g. ``'+0.71 d2 -0.71 d3'`` (file units).
    fixed : tuple of str
        Variables at an active bound (bounded), held fixed.
    position_noise : ndarray, shape ``(3, 3)``
        Covariance of one position measurement's noise (robot length unit squared).
    basis : ndarray, shape ``(n_x, rank)``
        Determined directions ``T`` in column-scaled coordinates (orthonormal).
    inverse_hessian : ndarray, shape ``(rank,)``
        ``diag((T^T K^T K T)^-1)`` of the estimator's normal matrix on ``T`` (``K`` the stacked factor).
    basis_covariance : ndarray, shape ``(rank, rank)``
        ``Cov(z)`` of the coordinates on :attr:`basis` (``xi = T z``).
    row_covariance : ndarray, shape ``(rows, rows)``
        Covariance of the whitened data rows of one pose (the noise model ``D_i``, block
        diagonal per group).
    model_error : float
        Standard deviation (robot length unit, per component) of the position error the noise and
        the parameter covariance do not explain (:mod:`optcal.problem.model_error`; 0 until
        estimated, see :func:`with_model_error`).
    tail_dof : float
        Degrees of freedom ``nu`` of the Student t that the leave-one-out position errors follow
        (:func:`optcal.problem.model_error.estimate_tail_dof`; ``inf``: Gaussian, also until estimated).
        The 95 % ellipsoid of a predicted error uses its radius; the covariance is unchanged.
    bias_cov : ndarray, shape ``(n_x, n_x)``, or None
        Expected ``b b^T`` of the estimator's bias (regularized: the shrinkage under the prior the
        penalty states, module docstring; zero or None for unbiased estimators), internal units.
    basis_bias_covariance : ndarray, shape ``(rank, rank)``, or None
        The same on :attr:`basis`.
    residual_dof : float
        Degrees of freedom of the residuals the position noise (and the model error) are
        estimated from: the position rows' redundancy number (all rows' for rows whitened by file
        covariances: ``rows - rank``); ``inf`` until known.
    """

    method: str
    names: tuple
    cov: np.ndarray
    rank: int
    condition_number: float
    sigma: dict
    redundancy: dict
    source: str
    not_determined: tuple = ()
    fixed: tuple = ()
    position_noise: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))
    basis: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    inverse_hessian: np.ndarray = field(default_factory=lambda: np.zeros(0))
    basis_covariance: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    row_covariance: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    model_error: float = 0.0
    tail_dof: float = math.inf
    bias_cov: np.ndarray = None
    basis_bias_covariance: np.ndarray = None
    residual_dof: float = math.inf

    @property
    def mse(self) -> np.ndarray:
        """``cov + bias_cov`` ``(n_x, n_x)``: the mean squared error of the estimate (= ``cov`` for
        unbiased estimators), what a predicted error propagates."""
        return self.cov if self.bias_cov is None else self.cov + self.bias_cov

    @property
    def basis_mse(self) -> np.ndarray:
        """:attr:`mse` on :attr:`basis` ``(rank, rank)``."""
        b = self.basis_bias_covariance
        return self.basis_covariance if b is None else self.basis_covariance + b

    @property
    def scale_dof(self) -> float:
        """Degrees of freedom of the predicted covariance's estimated scale: :attr:`residual_dof`
        when the noise or a model error is estimated from the residuals, ``inf`` (known) for a
        stated noise alone (:mod:`optcal.problem.model_error`, "Estimated scale")."""
        return self.residual_dof if self.source != "stated" or self.model_error > 0 else math.inf

    @property
    def scale_factor(self) -> float:
        """``d / (d - 2)`` for ``d = scale_dof > 2`` (1 otherwise): the predictive covariance of an
        error whose covariance is known up to a scale estimated with ``d`` degrees of freedom is
        this multiple of the plug-in covariance (the multivariate t's covariance)."""
        d = self.scale_dof
        return d / (d - 2.0) if math.isfinite(d) and d > 2 else 1.0

    def to_dict(self, robot, kept_names=(), kept_cov=None) -> dict:
        """JSON form (noise in the robot file's units; correlations of ``kept_cov`` by name)."""
        sig = {k: (v * robot.angle_factor if k == "rotation" else v) for k, v in self.sigma.items()}
        out = {"method": self.method, "rank": self.rank, "condition_number": _fin(self.condition_number),
               "noise_source": self.source, "sigma": {k: _fin(v) for k, v in sig.items()},
               "redundancy": {k: _fin(v) for k, v in self.redundancy.items()},
               "not_determined": list(self.not_determined), "fixed": list(self.fixed),
               "model_error": _fin(self.model_error), "tail_dof": _fin(self.tail_dof),
               "scale_dof": _fin(self.scale_dof),
               "units": {"position": robot.length_unit, "rotation": robot.angle_unit}}
        if kept_cov is not None:
            out["correlations"] = [{"a": a, "b": b, "r": r} for a, b, r in correlations(kept_names, kept_cov)]
        return out


def _fin(v):
    return None if v is None or not math.isfinite(v) else float(v)


def parameter_uncertainty(problem, x, data_jacobian=None) -> Uncertainty:
    """The covariance of the solution ``x`` of ``problem`` (module docstring).

    Parameters
    ----------
    problem : CalibrationProblem
    x : array_like, shape ``(n_x,)``
    data_jacobian : ndarray, shape ``(k, n_x)``, optional
        The solver's last data Jacobian at ``x`` (whole or compressed, :mod:`.reduction`): used
        instead of a pass over the data when the rows form one noise group.

    Returns
    -------
    Uncertainty
    """
    x = np.asarray(x, dtype=float)
    c = np.asarray(problem.column_scales, dtype=float)
    groups = row_groups(problem)
    white, shown, red, source = group_sigmas(problem, x, groups)
    shape = group_covariances(groups, white)
    R_total, R_parts = noise_factors(problem, x, c, groups, shape, data_jacobian)
    B, fixed = feasible_basis(problem, x, c)
    if not np.all(np.isfinite(R_total)):  # a non-finite Jacobian: nothing determined
        B = B[:, :0]
    stack = R_total @ B
    if problem.lam > 0:
        stack = np.vstack([stack, (np.sqrt(problem.lam) * problem.regularization_scaling * c)[:, None] * B])
    rank_cap = problem.analysis.rank if problem.lam == 0 else None  # the data alone: at most the analysis' rank
    T, inv, s, rest = determined_directions(stack, B, problem.analysis.rtol, rank_cap)
    k = T.shape[1]
    cov_z, cov = sandwich(T, inv, R_parts, c)
    bias_z, bias = sandwich(T, inv, _prior_factor(problem, c, white, red), c)
    vl = problem.variable_layout
    factors = vl.file_factors()
    loose = [describe_direction(c * v, vl.names, factors) for v in rest.T]
    row_cov = np.zeros((problem.rows_per_pose, problem.rows_per_pose))
    for g, mask in groups:
        row_cov[np.ix_(mask, mask)] = shape[g]
    noise = (position_noise(problem, white) if source == "covariances"
             else shape["position"][:3, :3])
    return Uncertainty(method=_method(problem, fixed), names=tuple(vl.names), cov=cov, rank=k,
                       condition_number=float(s[0] / s[k - 1]) if k else math.inf, sigma=shown,
                       redundancy=red, source=source, not_determined=tuple(loose), fixed=fixed,
                       position_noise=noise, basis=T, inverse_hessian=inv, basis_covariance=cov_z,
                       row_covariance=row_cov, bias_cov=bias, basis_bias_covariance=bias_z,
                       residual_dof=float(red.get("position", sum(red.values()))))


def _prior_factor(problem, c, white, red) -> list:
    """``[sqrt(s^2 lam) diag(S c)]`` ``(n_x, n_x)``, the factor of ``s^2 lam S^2`` (column-scaled):
    the bias part of the mean squared error (module docstring), ``s^2`` the pooled whitened row
    variance ``sum_g s_g^2 R_g / sum_g R_g``; ``[]`` without regularization."""
    if not problem.lam > 0:
        return []
    total = sum(red.values())
    s2 = (sum(white[g] ** 2 * red[g] for g in white) / total if total > 0
          else float(np.mean([w ** 2 for w in white.values()])))
    return [np.diag(math.sqrt(s2 * problem.lam) * problem.regularization_scaling * c)]


def with_model_error(unc: Uncertainty, model_error: float) -> Uncertainty:
    """``unc`` with its :attr:`Uncertainty.model_error` set."""
    return dataclasses.replace(unc, model_error=float(model_error))


def _method(problem, fixed) -> str:
    kind, lam = problem.kind, problem.lam
    if kind == "reduced":
        return "least squares on the identifiable parameters: sigma^2 (J^T J)^-1 (per-group sigma: sandwich)"
    if kind == "constrained":
        return "least squares on the constraints' null space N: N (N^T J^T J N)^+ N^T J^T Sigma J (...)^+"
    if kind == "full":
        return "minimum-norm least squares: J^+ Sigma J^+T on the identifiable subspace"
    reg = (f"Tikhonov (lambda {lam:.3g}) sandwich (J^T J + lam S^2)^-1 J^T Sigma J (J^T J + lam S^2)^-1; "
           "predictions add its shrinkage bias under the penalty's prior, s^2 lam H^-1 S^2 H^-1"
           if lam > 0 else "least squares J^+ Sigma J^+T on the identifiable subspace")
    if kind == "bounded":
        return f"{reg}, the {len(fixed)} parameters at an active bound held fixed"
    return reg


def combination_covariance(problem, unc: Uncertainty) -> np.ndarray:
    """Covariance ``(rank_a, rank_a)`` of the identifiable combinations ``analysis.kept``
    (``combination @ dp``), internal units."""
    A = problem.analysis.combination @ problem.P
    return A @ unc.cov @ A.T


def combination_std(problem, unc: Uncertainty, kept_cov=None) -> dict:
    """``{kept name: standard deviation}`` in the robot file's units (``kept_cov``: the
    :func:`combination_covariance` when the caller has it)."""
    kept_cov = combination_covariance(problem, unc) if kept_cov is None else kept_cov
    std = np.sqrt(np.clip(np.diag(kept_cov), 0.0, None))
    std = std * problem.file_factors[problem.kept_indices]
    return {n: float(v) for n, v in zip(problem.analysis.kept, std) if math.isfinite(v)}


def correlations(names, cov, limit: float = CORRELATION_LIMIT) -> list:
    """``[(a, b, r)]`` of the pairs with ``|r| > limit`` (``r = C_ab / sqrt(C_aa C_bb)``), by
    decreasing ``|r|``; entries with zero variance are left out."""
    cov = np.asarray(cov, dtype=float)
    d = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    ok = d > 0
    out = []
    for i in range(len(names)):
        for j in range(i + 1, len(names)):
            if ok[i] and ok[j]:
                r = float(cov[i, j] / (d[i] * d[j]))
                if abs(r) > limit:
                    out.append((names[i], names[j], r))
    return sorted(out, key=lambda t: -abs(t[2]))


@dataclass(frozen=True, eq=False)
class PositionPredictor:
    """What the prediction at new joints needs, detached from the problem (picklable).

    Attributes
    ----------
    layout : ParameterLayout
    columns : tuple of int
        Kinematic-vector columns of the variables.
    kinematic : ndarray, shape ``(n_kin,)``
        Kinematic vector at the solution.
    backend : str
    """

    layout: object
    columns: tuple
    kinematic: np.ndarray
    backend: str

    def positions_and_jacobian(self, Q):
        """Tool positions ``(K, 3)`` and their Jacobian ``d p / d x`` ``(K, 3, n_x)`` at joints ``Q`` ``(K, N)``."""
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        be = make_backend(self.backend, self.layout, "position", Q, np.zeros((len(Q), 3)), self.columns)
        r, J = be.residual_and_jacobian(self.kinematic)
        return np.array(r), np.asarray(J).reshape(len(Q), 3, -1)


def predictor(problem, x) -> PositionPredictor:
    """The :class:`PositionPredictor` of ``problem`` at ``x``."""
    return PositionPredictor(problem.layout, tuple(problem.kinematic_columns), problem.kinematic(x),
                             problem.backend_name)


def predicted_position_covariance(pred: PositionPredictor, unc: Uncertainty, Q, model_error=None,
                                  noise: bool = True) -> np.ndarray:
    """Covariance ``(K, 3, 3)`` of the error of a position measured at joints ``Q`` ``(K, N)``
    against the calibrated model's prediction:
    ``J_p MSE(x) J_p^T`` ``+`` the noise of one measurement (``noise``) ``+ model_error^2 I``
    (robot length unit; ``J_p`` the position Jacobian at each pose, frames included; ``MSE(x)``
    :attr:`Uncertainty.mse`, the covariance plus a biased estimator's expected squared bias;
    ``model_error`` None: :attr:`Uncertainty.model_error`), all times
    :attr:`Uncertainty.scale_factor` (the scale of all three is estimated from the residuals)."""
    model_error = unc.model_error if model_error is None else model_error
    _, Jp = pred.positions_and_jacobian(Q)
    C = np.einsum("kia,ab,kjb->kij", Jp, unc.mse, Jp)
    if noise:
        C = C + unc.position_noise[None]
    if model_error:
        C = C + float(model_error) ** 2 * np.eye(3)[None]
    C = C * dataclasses.replace(unc, model_error=float(model_error)).scale_factor
    return 0.5 * (C + C.transpose(0, 2, 1))
