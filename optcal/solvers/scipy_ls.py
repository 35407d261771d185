"""``scipy``: :func:`scipy.optimize.least_squares` with the problem's CasADi Jacobian.

``method='trf'`` when the problem has bounds (or has fewer residual rows than variables, which
``'lm'`` (MINPACK) cannot take), ``'lm'`` otherwise; ``extra={'method': ...}`` overrides.
``x_scale`` is the problem's column scaling (lengths 1, angles ``1/L``): the scaled coordinates
of :class:`~optcal.solvers.space.ScaledSpace` are passed to scipy, so constraints ``C x = 0`` are
eliminated (``x = N z``) and bounds are divided by the scales. ``ftol = xtol = gtol =
options.tol`` (default 1e-12, floored at machine epsilon), ``max_nfev = max_iter + 1`` (the
start plus one residual evaluation per iteration).

Robust losses: IRLS (the same M-estimator as optcal's other back ends, on the per-pose residual
norm): outer iterations with fixed weights, each a full scipy solve, until the weights change
by less than ``1e-10`` (at most ``max_iter`` outer iterations). scipy's own per-component
``loss=`` is not used, so every back end minimizes the same objective.

History: one record per Jacobian evaluation (scipy evaluates it once per accepted iteration).
"""
from __future__ import annotations

import numpy as np

from .base import Solver
from .result import Solution
from .space import ScaledSpace, iteration_cost
from .status import Status, parse_extra

STATUS_MAP = {
    -1: Status.SOLVER_FAILURE,   # improper input / lm failed
    0: Status.MAX_ITERATIONS,    # max_nfev reached
    1: Status.CONVERGED,         # gtol
    2: Status.CONVERGED,         # ftol
    3: Status.CONVERGED,         # xtol
    4: Status.CONVERGED,         # ftol and xtol
}


class ScipySolver(Solver):
    """scipy.optimize.least_squares (see the module docstring)."""

    name = "scipy"
    supports = frozenset({"full", "reduced", "constrained", "regularized", "bounded"})
    OPTIONS = {"method": (None, ("trf", "dogbox", "lm"))}  # None: trf with bounds or few rows, else lm
    requires = ("scipy",)
    STATUS_MAP = STATUS_MAP

    def _solve(self, problem, options, recorder):
        from scipy.optimize import least_squares

        space = ScaledSpace(problem)
        z = space.z(self.start(problem, options))
        lo, hi = space.bounds()
        bounded = bool(np.any(np.isfinite(lo)) or np.any(np.isfinite(hi)))
        if bounded:
            z = np.clip(z, np.where(np.isfinite(lo), lo, -np.inf), hi)
        method = parse_extra(self.name, options.extra, self.OPTIONS)["method"] or ("trf" if bounded or problem.n_rows < space.n_z else "lm")
        tol = max(float(options.tol), float(np.finfo(float).eps))
        robust = problem.formulation.is_robust
        rw = problem.robust_weights(space.x(z)) if robust else None
        state = {"last": None}

        def fun(zz):
            return space.residual(zz, state["rw"])

        def jac(zz):
            r, J = space.residual_and_jacobian(zz, state["rw"])
            x = space.x(zz)
            step = 0.0 if state["last"] is None else float(np.linalg.norm(x - state["last"]))
            if state["last"] is not None:
                recorder.record(x, iteration_cost(problem, x, r), step)
            state["last"] = x
            return J

        r0_norm = None if robust else float(np.linalg.norm(space.residual(z, None)))
        nfev = njev = 0
        native = None
        for outer in range(1, (int(options.max_iter) if robust else 1) + 1):
            state["rw"] = rw
            try:
                sol = least_squares(fun, z, jac=jac, bounds=(lo, hi) if bounded else (-np.inf, np.inf),
                                    method=method, x_scale=1.0, ftol=tol, xtol=tol, gtol=tol,
                                    max_nfev=int(options.max_iter) + 1)
            except (ValueError, np.linalg.LinAlgError) as exc:
                return Solution(space.x(z), Status.SOLVER_FAILURE, f"scipy least_squares failed: {exc}",
                                stats={"method": method})
            z, native = sol.x, int(sol.status)
            nfev += int(sol.nfev)
            njev += int(sol.njev or 0)
            if not robust:
                break
            rw_new = problem.robust_weights(space.x(z))
            change = float(np.max(np.abs(rw_new - rw)))
            rw = rw_new
            if change <= 1e-10:
                break
        x = space.x(z)
        status = self.map_status(native)
        reason = f"scipy {method}: {sol.message}"
        if status is Status.MAX_ITERATIONS and r0_norm and float(np.linalg.norm(sol.fun)) <= tol * r0_norm:
            # trf's relative tests never fire once the residual is at round-off (ftol of a ~0 cost)
            status, reason = Status.CONVERGED, f"{reason}; residual below tol * initial residual (round-off level)"
        return Solution(x, status, reason,
                        stats={"method": method, "native_status": native, "nfev": nfev, "njev": njev})
