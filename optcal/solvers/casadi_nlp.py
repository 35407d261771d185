"""The shared CasADi ``nlpsol`` back end of ``ipopt`` and ``sqp``: :class:`NlpsolSolver`, :func:`cached_nlpsol`.

The NLP (built once per problem structure and option set, then cached)::

    minimize_xi   w/2 ||r(S_c xi; par)||^2          (regularization rows included, paper eq. 35)
    subject to    lower / S_c <= xi <= upper / S_c  (box bounds, ``bounded``)
                  C S_c xi = 0                      (linear equalities, ``constrained``)

``r`` is :meth:`CalibrationProblem.casadi_model` ``.r``, parametric in the data ``par``
(:meth:`CalibrationProblem.casadi_parameters`), so one ``nlpsol`` serves every problem of the
same :attr:`~optcal.problem.CalibrationProblem.structure_key`. ``S_c`` = ``diag(column_scales)``
(1 for lengths, ``1/L`` for angles): the solver works on ``xi = x / column_scales``, all in length
units, which makes the columns comparable. ``w = 1 / ||grad f(x0)||_inf`` (:func:`objective_scale`,
a parameter of the NLP; capped above the round-off level for a start at the optimum) makes the
solvers' gradient tolerances relative to the starting gradient (Ipopt's own NLP scaling is off).

Hessian (extra option ``hessian``):

* ``'gauss-newton'`` (default): ``sigma_f * (J^T J + mu I)`` with ``J = dr/dxi`` and a tiny
  ``mu`` (extra option ``proximal``, default 1e-10 of the mean diagonal) that keeps it definite
  on the rank-deficient formulations (``hess_lag`` given to nlpsol; the constraints are
  linear, so their curvature is zero). Positive semidefinite, cheap
  (no second derivatives of the kinematics) and exact at a zero-residual solution;
* ``'exact'``: CasADi's exact Hessian of the Lagrangian (``J^T J + sum_i r_i d2r_i``), quadratic
  convergence also on large-residual data, about 10x slower per iteration here.

Robust losses are not supported (``robust = False``): one nlpsol call solves one fixed NLS, and
IRLS would need a full NLP solve per reweighting; use the ``gauss-newton``,
``levenberg-marquardt``, ``cvxpy`` or ``clarabel`` back ends.

History: an ``iteration_callback`` (cached with the solver) records every iterate; the
:class:`~optcal.solvers.history.HistoryRecorder` then gets ``problem.cost`` of each. A run that
ends with a higher cost than it started returns the best recorded iterate with status
``DIVERGED``.
"""
from __future__ import annotations

import threading
from functools import lru_cache

import numpy as np

from ..problem.casadi_model import build_casadi_model
from ..problem.formulation import KINDS
from .base import Solver
from .result import Solution
from .status import Status, parse_extra


class _IterateLog:
    """A CasADi ``iteration_callback`` that stores the iterates ``xi`` ``(n_x,)`` it sees."""

    def __init__(self, n_x: int, n_g: int, n_p: int):
        import casadi as ca

        log = self
        sizes = {"x": (n_x, 1), "f": (1, 1), "g": (n_g, 1), "lam_x": (n_x, 1), "lam_g": (n_g, 1),
                 "lam_p": (n_p, 1)}

        class Callback(ca.Callback):
            def __init__(self):
                ca.Callback.__init__(self)
                self.construct("optcal_iterates", {})

            def get_n_in(self):
                return ca.nlpsol_n_out()

            def get_n_out(self):
                return 1

            def get_name_in(self, i):
                return ca.nlpsol_out(i)

            def get_name_out(self, i):
                return "ret"

            def get_sparsity_in(self, i):
                return ca.Sparsity.dense(*sizes[ca.nlpsol_out(i)])

            def eval(self, arg):
                log.iterates.append(np.array(arg[0], dtype=float).reshape(-1))
                return [0]

        self.iterates: list[np.ndarray] = []
        self.function = Callback()


class _CachedNlp:
    """One nlpsol with its iteration log and a lock (the log is per call)."""

    def __init__(self, solver, log):
        self.solver = solver
        self.log = log
        self.lock = threading.Lock()


@lru_cache(maxsize=32)
def cached_nlpsol(structure_key, column_scales: tuple, plugin: str, hessian: str, proximal: float,
                  plugin_options: tuple) -> _CachedNlp:
    """The scaled NLP of the module docstring as ``casadi.nlpsol(plugin)``, built once per key.

    Parameters
    ----------
    structure_key : tuple
        :attr:`CalibrationProblem.structure_key` (selects the cached symbolic model).
    column_scales : tuple of float, length ``n_x``
    plugin : {'ipopt', 'sqpmethod'}
    hessian : {'gauss-newton', 'exact'}
    proximal : float
        Gauss-Newton only: ``J^T J + proximal * mean(diag(J^T J)) I`` (strictly convex QPs on
        rank-deficient formulations).
    plugin_options : tuple of (key, value)
        nlpsol options in the hashable form of :func:`_hashable` (no option value is a tuple).
    """
    import casadi as ca

    model = build_casadi_model(structure_key)
    n_x = model.x.shape[0]
    s = ca.DM(np.asarray(column_scales, dtype=float))
    xi = ca.MX.sym("xi", n_x)
    par = ca.MX.sym("par", model.par.shape[0])
    w = ca.MX.sym("objective_scale")
    fg = ca.Function("calibration_fg", [model.x, model.par], [model.f, model.g], ["x", "par"], ["f", "g"])
    f, g = fg(s * xi, par)
    f = w * f
    opts = _unhashable(plugin_options)
    log = _IterateLog(n_x, g.shape[0], par.shape[0] + 1)
    opts["iteration_callback"] = log.function
    if hessian == "gauss-newton":
        _, J = model.jacobian_function(s * xi, par)
        Js = ca.mtimes(J, ca.diag(s))
        sigma = ca.MX.sym("lam_f")
        lam_g = ca.MX.sym("lam_g", g.shape[0])
        JtJ = ca.mtimes(Js.T, Js)
        H = sigma * w * (JtJ + (proximal / n_x) * ca.trace(JtJ) * ca.DM.eye(n_x))
        # Ipopt reads the upper triangle; sqpmethod wants the symmetric matrix
        H, out = (ca.triu(H), "triu_hess_gamma_x_x") if plugin == "ipopt" else (H, "hess_gamma_x_x")
        opts["hess_lag"] = ca.Function("nlp_hess_l", [xi, ca.vertcat(par, w), sigma, lam_g], [H],
                                       ["x", "p", "lam_f", "lam_g"], [out])
    solver = ca.nlpsol(f"optcal_{plugin}", plugin, {"x": xi, "p": ca.vertcat(par, w), "f": f, "g": g}, opts)
    return _CachedNlp(solver, log)


#: Both nlpsol back ends floor their gradient tolerance at this value.
TOL_FLOOR = 1e-10


def objective_scale(problem, x0, tol: float = TOL_FLOOR) -> float:
    """``w = 1 / ||grad f(x0)||_inf`` (gradient in ``xi``): the NLP minimizes ``w f``, so the
    solvers' gradient tolerances are relative to the starting gradient (1 if it is 0).

    ``w`` is capped so that ``tol`` stays 10 times above the round-off of the scaled gradient,
    ``max_j ||J_j|| * eps ||W y||`` (:meth:`CalibrationProblem.roundoff_residual_norm`): a start at
    the optimum (a warm start, a re-weighted re-solve) has a round-off gradient, and a tolerance
    relative to it cannot be met (Ipopt then ran to ``max_iter`` at the solution).

    Both need only ``J^T J`` and ``J^T r``: the blockwise-reduced rows
    (:meth:`CalibrationProblem.reduced_residual_and_jacobian`, ``O(n_x)`` rows) give them without
    the whole ``(n_rows, n_x)`` Jacobian.
    """
    r, J = problem.reduced_residual_and_jacobian(x0)
    Js = J * problem.column_scales[None, :]
    gmax = float(np.max(np.abs(Js.T @ r), initial=0.0))
    w = 1.0 / gmax if np.isfinite(gmax) and gmax > 0 else 1.0
    roundoff = float(np.max(np.linalg.norm(Js, axis=0), initial=0.0)) * problem.roundoff_residual_norm()
    if np.isfinite(roundoff) and roundoff > 0:
        w = min(w, 0.1 * tol / roundoff)
    return w


def _hashable(options: dict) -> tuple:
    """Nested option dict -> nested tuple of sorted ``(key, value)`` pairs (cache key)."""
    return tuple(sorted((k, _hashable(v) if isinstance(v, dict) else v) for k, v in options.items()))


def _unhashable(pairs: tuple) -> dict:
    """Inverse of :func:`_hashable`."""
    return {k: (_unhashable(v) if isinstance(v, tuple) else v) for k, v in pairs}


class NlpsolSolver(Solver):
    """Shared machinery of the CasADi nlpsol back ends (subclasses set ``plugin`` and options).

    Subclasses define ``plugin`` (nlpsol plugin name), ``OPTIONS`` (extra options,
    ``{key: (default, choices or type)}``), :meth:`hessian` and :meth:`plugin_options`.
    """

    plugin: str = ""
    supports = frozenset(KINDS)
    requires = ("casadi",)
    robust = False
    OPTIONS: dict = {}

    def hessian(self, settings: dict) -> str:
        """``'gauss-newton'`` or ``'exact'``."""
        raise NotImplementedError

    def plugin_options(self, settings: dict, options) -> dict:
        """nlpsol options for these settings and :class:`SolveOptions`."""
        raise NotImplementedError

    def native_status(self, stats: dict) -> str:
        return str(stats.get("return_status", "unknown"))

    def _solve(self, problem, options, recorder):
        settings = parse_extra(self.name, options.extra, self.OPTIONS)
        scales = np.asarray(problem.column_scales, dtype=float)
        entry = cached_nlpsol(problem.structure_key, tuple(float(v) for v in scales), self.plugin,
                              self.hessian(settings), float(settings["proximal"]),
                              _hashable(self.plugin_options(settings, options)))
        x0 = self.start(problem, options)
        k = problem.constraint_matrix.shape[0]
        w = objective_scale(problem, x0, max(float(options.tol), TOL_FLOOR))
        args = dict(x0=x0 / scales, p=np.append(problem.casadi_parameters(), w), lbx=problem.lower / scales,
                    ubx=problem.upper / scales, lbg=np.zeros(k), ubg=np.zeros(k))
        with entry.lock:
            entry.log.iterates = []
            sol = entry.solver(**args)
            stats = dict(entry.solver.stats())
            iterates = entry.log.iterates
            entry.log.iterates = []
        xs = [xi * scales for xi in iterates]
        if xs and np.allclose(xs[0], x0, rtol=1e-15, atol=1e-300):
            xs = xs[1:]  # the callback's first call is the starting point (already recorded)
        prev = x0
        for x in xs:
            recorder.record(x, problem.cost(x), float(np.linalg.norm((x - prev) / scales)))
            prev = x
        x = np.asarray(sol["x"], dtype=float).reshape(-1) * scales
        if not xs or not np.array_equal(xs[-1], x):
            recorder.record(x, problem.cost(x), float(np.linalg.norm((x - prev) / scales)))
        native = self.native_status(stats)
        status = self.map_status(native)
        reason = f"{self.plugin}: {native}"
        if not problem.cost(x) <= recorder.records[0].cost and recorder.best_x is not None:
            x = recorder.best_x  # ended worse than it started (e.g. inaccurate QP steps)
            status, reason = Status.DIVERGED, f"{reason}; cost grew, best iterate returned"
        lam_x = np.asarray(sol["lam_x"], dtype=float).reshape(-1) / scales / w
        return Solution(x, status, reason, int(stats.get("iter_count", len(xs))),
                        {"native_status": native, "iter_count": int(stats.get("iter_count", len(xs))),
                         "hessian": self.hessian(settings), "lam_x": tuple(float(v) for v in lam_x),
                         "lam_g": tuple(float(v) for v in np.asarray(sol["lam_g"]).reshape(-1) / w),
                         "objective_scale": w})
