"""The calibration problem: one nonlinear least-squares model for every solver.

Given a layout (the free error parameters ``dp``, shape ``(n,)``), measurements and a
:class:`~optcal.problem.formulation.Formulation`, :class:`CalibrationProblem` exposes

* **variables** ``x`` ``(n_x,)``, internal units (lengths in the robot's unit, angles in
  radians), unscaled. ``dp = to_full(x) = P x`` with ``P`` ``(n, n_x)``: identity except for
  ``reduced`` where ``x`` are the kept (identifiable) parameters and the redundant ones are 0.
  :attr:`CalibrationProblem.column_scales` ``(n_x,)`` (1 for lengths, ``1/L`` for angles) is
  the recommended scaling for solvers: ``x = column_scales * xi`` makes columns comparable.
* **residual** (paper eq. 35, 36 as a nonlinear model) ``r(x)`` ``(n_rows,)``::

      r_i = sqrt(rw_i) W_i (f(q_i, p0 + E P x) - y_i)     data rows, pose by pose (M * rows)
      r_reg = sqrt(lam) S_x x                              n_x rows, only when lam > 0

  ``f`` position (3 rows) or pose (3 position rows + 3 rotation rows
  ``vee(skew(R_meas^T R))``, radians, end frame): the measurement data are one ``position`` or
  ``pose`` block of a campaign, whose type (:attr:`measure_type`, :mod:`optcal.measurement_types.position`,
  :mod:`optcal.measurement_types.pose`) gives the rows per pose, the observation data ``y`` and the
  per-row weighting. ``W_i`` weights pose ``i``:

  - without covariances, ``W_i = sqrt(w_i) diag(1, 1, 1[, ell, ell, ell])`` with ``w_i`` the
    per-sample weight (1 when absent) and ``ell`` = :attr:`rotation_scale` (default: the
    robot's characteristic length ``L``), so a rotation error of ``delta`` rad counts like a
    position error of ``ell * delta`` (an end-point lever of length ``ell``);
  - with covariances ``Sigma_i`` (length unit / radians), ``W_i = sqrt(w_i) L_i^{-1}``,
    ``Sigma_i = L_i L_i^T`` (whitening; the rotation scale is then not applied).

  ``rw_i`` are robust IRLS weights passed by the solver (:mod:`optcal.problem.robust`;
  default 1).
* **objective** ``1/2 ||r||^2`` = ``1/2 ||r_data||^2 + 1/2 lam ||S_x x||^2``; with a robust loss
  :meth:`cost` is ``sum_i rho(||r_i||) + 1/2 lam ||S_x x||^2``.
* **Jacobian** ``J = dr/dx`` ``(n_rows, n_x)`` from CasADi AD (``backend='casadi'`` VM, ``'casadi-c'``
  generated C) or the numpy closed form (``backend='numpy'``, same values to round-off); ``'auto'``
  (default) takes the fastest available. Evaluation runs in fixed-size pose blocks;
  :meth:`reduced_residual_and_jacobian` reduces the data rows blockwise (:mod:`optcal.problem.reduction`).
* **start** :attr:`x0` ``(n_x,)``: the nominal robot, with the base/tool frames (when calibrated) at
  their closed-form estimate (:mod:`optcal.problem.frame_start`, :attr:`frame_start`): the frames'
  errors are the start frame minus the file's frame, joint errors 0;
* **bounds** :attr:`lower`, :attr:`upper` ``(n_x,)`` (``+-inf`` where none; a single bound acts on the
  robot's error parameters only, the base/tool frames are free unless bounded by name);
* **linear equality constraints** ``C x = 0``: :attr:`constraint_matrix` ``(k, n_x)`` and an orthonormal
  basis of its null space :attr:`nullspace` ``(n_x, n_z)`` (solvers without constraints use ``x = N z``);
* **regularization** :attr:`lam` and :attr:`regularization_scaling` ``S_x`` ``(n_x,)`` (0 for the
  base/tool frame parameters unless the formulation's ``scaling`` names them); with
  ``Formulation(lam='gcv'|'lcurve')`` the value comes from ``optcal.problem.lambda_choice.choose_lambda(
  problem_with_lam_0, method)`` (anything ``float()`` accepts, kept as :attr:`lambda_choice`);
* the **symbolic model** :meth:`casadi_model` (:mod:`optcal.problem.casadi_model`) with its data
  :meth:`casadi_parameters`, cached by :attr:`structure_key` across problems.

The redundancy analysis (:attr:`analysis`) is run on the layout with the calibration poses,
linearized at the start, with the formulation's ``keep`` preference.
A problem is never mutated by solving it; it holds no per-solve state.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from .. import linalg
from ..analysis.numeric import check_keep, identifiability
from ..errors import ProblemError
from ..kinematics import MEASURES, kinematics_for
from ..lazy import lazy_module
from ..measurement_types.registry import measure_type
from .backends import BACKENDS, make_backend, resolve_backend
from .casadi_model import build_casadi_model
from .formulation import Formulation
from .formulation_terms import (LeastSquaresRows, bounds, equality_constraints, measurement_location,
                                regularization_scaling, whitening)
from .frame_start import problem_start, start_variables
from .noise import NoiseModel
from .reduction import compressed_residual_and_jacobian
from .robust import irls_weights, robust_cost

_lambda_choice = lazy_module("optcal.problem.lambda_choice")  # loaded for a lambda chosen on the data only


class CalibrationProblem(LeastSquaresRows):
    """A calibration problem (see the module docstring).

    Parameters
    ----------
    layout : ParameterLayout
        Free error parameters (base/tool frames included when calibrated), ``(n,)``.
    measurements : MeasurementSet
        ``M`` calibration measurements.
    measure : {'position', 'pose'}
    formulation : Formulation or str, optional
        Default ``Formulation('reduced')``; a string is the kind with default options.
    backend : {'auto', 'casadi', 'casadi-c', 'numpy'}
        Evaluation of the residual and Jacobian (:mod:`optcal.problem.backends`); ``'auto'``
        (default) is resolved once (generated C, else numpy) and kept as :attr:`backend_name`.
    rotation_scale : float, optional
        ``ell`` of the rotation rows (default ``L``), ignored with covariances.
    analysis : Identifiability, optional
        A precomputed analysis of ``layout`` on these poses (reused, e.g. by :meth:`with_lambda`).
    noise : NoiseModel, optional
        Stated measurement uncertainties (:mod:`optcal.problem.noise`): with both, the rotation
        scale is ``sigma_position / sigma_rotation`` (unless ``rotation_scale`` is given).
    start : {'closed-form', 'nominal'} or FrameStart
        Start of the base/tool frames: the closed-form estimate on these measurements (default),
        the file's frames, or a ready :class:`~optcal.problem.frame_start.FrameStart`.

    Raises
    ------
    ProblemError
        Inconsistent data and layout, unknown measure or backend, bad bounds or constraints.
    """

    def __init__(self, layout, measurements, measure: str = "position", formulation=None, *,
                 backend: str = "auto", rotation_scale: float | None = None, analysis=None,
                 noise=None, start="closed-form"):
        if formulation is None:
            formulation = Formulation("reduced")
        elif isinstance(formulation, str):
            formulation = Formulation(formulation)
        self.layout = layout
        self.measurements = measurements
        self.measure = measure
        self.formulation = formulation
        self.backend_name = resolve_backend(backend, layout.robot) if backend in BACKENDS else backend
        self._analysis = analysis
        self.noise = noise if noise is not None else NoiseModel()
        if rotation_scale is None:
            rotation_scale = self.noise.rotation_scale
        robot = layout.robot
        ms = measurements
        if measure not in MEASURES:
            raise ProblemError(f"measure {measure!r}: expected 'position' or 'pose'")
        if backend not in BACKENDS:
            raise ProblemError(f"backend {backend!r}: expected one of {', '.join(BACKENDS)}")
        if ms.q.shape[1] != robot.n_joints:
            raise ProblemError(f"{measurement_location(ms)}: {ms.q.shape[1]} joint values per row, robot "
                               f"'{robot.name}' has {robot.n_joints} joints")
        if layout.n == 0:
            raise ProblemError(f"robot '{robot.name}': no free error parameter to identify")
        self.measure_type = mt = measure_type(measure)  # a campaign's position or pose block type
        self.rows_per_pose = rows = mt.rows({})
        self.n_poses = m = ms.n_poses
        if m * rows < 1:
            raise ProblemError(f"{measurement_location(ms)}: no measurements")
        self.Y = mt.targets(ms)
        if formulation.keep is not None:
            check_keep(layout, formulation.keep, f"formulation {formulation.kind}, field 'keep'")
        self.frame_start = problem_start(layout, ms, measure, start)
        if formulation.kind in ("reduced", "constrained") and formulation.constraints is None:
            self.variable_layout = self.analysis.reduced_layout if formulation.kind == "reduced" else layout
        else:
            self.variable_layout = layout
        vl = self.variable_layout
        self.n_x = vl.n
        self.P = layout.embedding(vl)
        self.P.setflags(write=False)
        self.kinematic_columns = tuple(vl.columns)
        self._p0 = layout.nominal_kinematic
        self._kin_cols = np.asarray(vl.columns, dtype=int)
        self.column_scales = vl.column_scales()
        self.file_factors = layout.file_factors()  # file units per internal unit, (n,)
        self.rotation_scale = float(robot.characteristic_length() if rotation_scale is None else rotation_scale)
        self._W = whitening(ms, rows, measure, self.rotation_scale)
        # diagonal blocks (no covariances): keep the diagonal for a cheaper product
        self._W_diag = None if ms.covariances is not None else np.einsum("mii->mi", self._W).copy()
        self._W_unit = self._W_diag is not None and bool(np.all(self._W_diag == 1.0))
        self._roundoff = None  # roundoff_residual_norm, computed on first use
        self.lower, self.upper = bounds(formulation, vl)
        self.constraint_matrix = equality_constraints(
            formulation, self.n_x, lambda: self.layout.indices(self.analysis.dropped) if self.analysis.dropped else [])
        self.nullspace = (linalg.null_space(self.constraint_matrix) if len(self.constraint_matrix)
                          else np.eye(self.n_x))
        self.regularization_scaling = regularization_scaling(formulation, vl)
        self._backend = make_backend(self.backend_name, layout, measure, np.asarray(ms.q), self.Y,
                                     self.kinematic_columns)
        self.n_data = m * rows
        self.lam_method = formulation.lambda_method
        if self.lam_method is not None:
            self.lam = 0.0
            self.lambda_choice = _lambda_choice.choose_lambda(self.with_lambda(0.0), self.lam_method)
            lam = float(self.lambda_choice)
            if not (np.isfinite(lam) and lam >= 0):
                raise ProblemError(f"formulation {formulation.kind}: the {self.lam_method} choice gave "
                                   f"lambda = {lam!r}")
            self.lam = lam
        else:
            self.lambda_choice = None
            self.lam = float(formulation.lam or 0.0)
        self.n_rows = self.n_data + (self.n_x if self.lam > 0 else 0)
        for a in (self.lower, self.upper, self.constraint_matrix, self.nullspace, self.regularization_scaling,
                  self.column_scales, self.file_factors):
            a.setflags(write=False)

    # ---- construction helpers -----------------------------------------------------------
    @property
    def analysis(self):
        """Redundancy analysis of :attr:`layout` on the calibration poses (computed once)."""
        if self._analysis is None:
            self._analysis = identifiability(self.layout, self.measure, Q=self.measurements.q,
                                             rtol=self.formulation.rtol, prefer=self.formulation.keep,
                                             dp=self.frame_start.dp, few_poses=True)
        return self._analysis

    @property
    def kept_indices(self) -> np.ndarray:
        """Layout indices of the identifiable (kept) parameters of :attr:`analysis`, ``(rank,)``."""
        if getattr(self, "_kept_idx", None) is None:
            self._kept_idx = self.layout.indices(self.analysis.kept)
            self._kept_var_idx = np.array([self.variable_layout.names.index(n) for n in self.analysis.kept])
        return self._kept_idx

    @property
    def kept_variable_indices(self) -> np.ndarray:
        """Indices into ``x`` of the kept parameters, ``(rank,)``."""
        self.kept_indices
        return self._kept_var_idx

    def parameters_file_units(self, dp) -> dict:
        """``{name: value}`` of errors ``dp`` ``(n,)`` in the robot file's units."""
        return dict(zip(self.layout.names, (np.asarray(dp) * self.file_factors).tolist()))

    def with_lambda(self, lam: float) -> "CalibrationProblem":
        """The same problem with Tikhonov weight ``lam`` (shares the analysis)."""
        f = self.formulation
        if f.kind not in ("regularized", "bounded"):
            raise ProblemError(f"formulation {f.kind}: only regularized and bounded take a lambda")
        return CalibrationProblem(self.layout, self.measurements, self.measure,
                                  dataclasses.replace(f, lam=float(lam)), backend=self.backend_name,
                                  rotation_scale=self.rotation_scale, analysis=self._analysis,
                                  noise=self.noise, start=self.frame_start)

    def with_backend(self, backend: str) -> "CalibrationProblem":
        """The same problem evaluated by another back end."""
        f = self.formulation
        if self.lam_method is not None:
            f = dataclasses.replace(f, lam=self.lam)
        return CalibrationProblem(self.layout, self.measurements, self.measure, f, backend=backend,
                                  rotation_scale=self.rotation_scale, analysis=self._analysis,
                                  noise=self.noise, start=self.frame_start)

    # ---- vectors ------------------------------------------------------------------------
    @property
    def x0(self) -> np.ndarray:
        """Starting point ``(n_x,)``: the nominal robot in the closed-form start frames.

        See :func:`optcal.problem.frame_start.start_variables` (zeros without calibrated frames).
        """
        if getattr(self, "_x0", None) is None:
            self._x0 = start_variables(self)
            self._x0.setflags(write=False)
        return self._x0.copy()

    def to_full(self, x) -> np.ndarray:
        """Errors of the whole layout ``dp = P x``, ``(n_x,) -> (n,)``."""
        return self.P @ np.asarray(x, dtype=float)

    def from_full(self, dp) -> np.ndarray:
        """Variables for errors ``dp`` ``(n,)`` (``P^T dp``: redundant entries are discarded)."""
        return self.P.T @ np.asarray(dp, dtype=float)

    def kinematic(self, x) -> np.ndarray:
        """Kinematic vector ``p0 + E P x``, ``(n_kin,)``."""
        p = self._p0.copy()
        p[self._kin_cols] += np.asarray(x, dtype=float)
        return p

    @property
    def kind(self) -> str:
        return self.formulation.kind

    # ---- evaluation ---------------------------------------------------------------------
    def _whiten(self, r, J, robust_weights, poses=slice(None)):
        """Apply ``sqrt(rw_i) W_i`` to raw ``r (m, rows)`` and ``J (m, rows, n_x)`` (or None) of the
        poses ``poses`` (default all; ``robust_weights`` is always ``(M,)``)."""
        sw = None if robust_weights is None else np.sqrt(np.asarray(robust_weights, dtype=float)[poses])
        if self._W_diag is not None:
            if sw is None and self._W_unit:  # unit weights (the usual position data): r copied, J as is
                r = np.array(r, dtype=float).reshape(-1)
                return r if J is None else (r, np.asarray(J, dtype=float).reshape(-1, self.n_x))
            w = self._W_diag[poses] if sw is None else self._W_diag[poses] * sw[:, None]
            r = (r * w).reshape(-1)
            return r if J is None else (r, (J * w[:, :, None]).reshape(-1, self.n_x))
        W = self._W[poses] if sw is None else self._W[poses] * sw[:, None, None]
        r = np.einsum("mij,mj->mi", W, r).reshape(-1)
        return r if J is None else (r, np.einsum("mij,mjk->mik", W, J).reshape(-1, self.n_x))

    def data_blocks(self, x, robust_weights=None, jacobian: bool = True):
        """Whitened data rows block by block (fixed-size pose blocks of the back end).

        Yields
        ------
        start, stop : int
            Poses of the block.
        r : ndarray, shape ``((stop - start) * rows,)``
        J : ndarray, shape ``((stop - start) * rows, n_x)``, or None without ``jacobian``
        """
        for a, b, r, J in self._backend.blocks(self.kinematic(x), jacobian):
            out = self._whiten(r, J, robust_weights, slice(a, b))
            yield (a, b, *out) if jacobian else (a, b, out, None)

    def reduced_residual_and_jacobian(self, x, robust_weights=None):
        """:meth:`residual_and_jacobian` with the data rows reduced blockwise (Cholesky of ``J^T J``
        or QR, :mod:`optcal.problem.reduction`), ``(n_x + 1 [+ n_x],)`` and ``(n_x + 1 [+ n_x], n_x)``:
        same norm, ``J^T J``, ``J^T r`` and least-squares steps, memory ``O(block)``. Problems of
        at most ``reduction.DIRECT_ROWS`` data rows get their whole rows."""
        return compressed_residual_and_jacobian(self, x, robust_weights)

    def raw_residual(self, x) -> np.ndarray:
        """Unweighted ``f(q_i, p) - y_i`` per pose, ``(M, rows)`` (length unit; radians for rotation
        rows), read-only: the back end remembers the last residuals it evaluated, so the checks and
        statistics of a solve re-read its final iterate's (:class:`~optcal.problem.backends.Backend`)."""
        return self._backend.residual(self.kinematic(x))

    def data_residual(self, x, robust_weights=None) -> np.ndarray:
        """Whitened data residual ``(M * rows,)``."""
        return self._whiten(self.raw_residual(x), None, robust_weights)

    def data_residual_and_jacobian(self, x, robust_weights=None):
        """Whitened data residual ``(M * rows,)`` and its Jacobian ``(M * rows, n_x)``."""
        r, J = self._backend.residual_and_jacobian(self.kinematic(x))
        return self._whiten(r, J, robust_weights)

    def roundoff_residual_norm(self) -> float:
        """Round-off size of the whitened data residual, ``eps ||W_i |y_i|||`` over the poses.

        A residual row is computed from values of the size of the measurement (``|y|`` for
        position rows, 1 for rotation rows), so its round-off is ``eps`` times that, whitened.
        It depends on the data and weights only: computed once (an ``O(M)`` pass) and kept.
        """
        if self._roundoff is None:
            mag = np.ones((self.n_poses, self.rows_per_pose))
            mag[:, :3] = np.abs(self.Y[:, :3])
            self._roundoff = float(np.finfo(float).eps * np.linalg.norm(self._whiten(mag, None, None)))
        return self._roundoff

    def pose_norms(self, r_data) -> np.ndarray:
        """Norm of each pose's rows of a data residual ``(M * rows,) -> (M,)``."""
        return np.linalg.norm(np.asarray(r_data)[: self.n_data].reshape(self.n_poses, -1), axis=1)

    def robust_weights(self, x) -> np.ndarray:
        """IRLS weights at ``x`` for the formulation's loss, ``(M,)`` (ones for 'linear')."""
        f = self.formulation
        if not f.is_robust:
            return np.ones(self.n_poses)
        return irls_weights(self.pose_norms(self.data_residual(x)), f.loss, f.loss_scale)

    def cost(self, x) -> float:
        """The formulation's true cost: robust loss of the data + ``1/2 lam ||S_x x||^2``."""
        f = self.formulation
        x = np.asarray(x, dtype=float)
        c = robust_cost(self.pose_norms(self.data_residual(x)), f.loss, f.loss_scale)
        if self.lam > 0:
            c += 0.5 * self.lam * float(np.sum((self.regularization_scaling * x) ** 2))
        return c

    # ---- symbolic model -----------------------------------------------------------------
    @property
    def structure_key(self) -> tuple:
        """Hashable key of the problem's structure (for caching symbolic models and nlpsol)."""
        kin = kinematics_for(self.layout)
        return (self.layout.robot, kin.base, kin.tool, self.measure, self.kinematic_columns,
                self.n_poses, int(self.constraint_matrix.shape[0]))

    def casadi_model(self):
        """The symbolic model (:class:`optcal.problem.casadi_model.CasadiModel`), cached by structure."""
        return build_casadi_model(self.structure_key)

    def casadi_parameters(self, robust_weights=None) -> np.ndarray:
        """Packed data ``par`` of :meth:`casadi_model` for this problem ``(n_par,)``.

        The model's regularization rows are always present (``n_x`` rows, zero when
        ``lam = 0``), so the model's residual has ``n_data + n_x`` rows.
        """
        sw = np.ones(self.n_poses) if robust_weights is None else np.sqrt(np.asarray(robust_weights, float))
        reg = np.sqrt(self.lam) * self.regularization_scaling if self.lam > 0 else np.zeros(self.n_x)
        return np.concatenate([np.asarray(self.measurements.q).reshape(-1), self.Y.reshape(-1),
                               self._W.transpose(0, 2, 1).reshape(-1), sw, reg,
                               self.constraint_matrix.T.reshape(-1)])

    # ---- evaluation on other data --------------------------------------------------------
    def predict_positions(self, x, Q) -> np.ndarray:
        """Tool positions of the robot with errors ``to_full(x)`` at joint values ``Q`` ``(K, N) -> (K, 3)``."""
        return kinematics_for(self.layout).positions(Q, self.kinematic(x))

    def predict_poses(self, x, Q) -> np.ndarray:
        """Tool poses ``(K, 4, 4)`` of the robot with errors ``to_full(x)``."""
        return kinematics_for(self.layout).fk(Q, self.kinematic(x))

    def __repr__(self) -> str:
        return (f"CalibrationProblem(robot={self.layout.robot.name!r}, measure={self.measure!r}, "
                f"formulation={self.formulation.describe()!r}, n_x={self.n_x}, poses={self.n_poses}, "
                f"backend={self.backend_name!r})")
