"""``'sqp'``: CasADi ``sqpmethod`` with a Gauss-Newton Hessian.

Same scaled NLP, constraints and caching as :mod:`optcal.solvers.ipopt`
(:class:`~optcal.solvers.ipopt.NlpsolSolver`): each SQP iteration solves the QP

    minimize_d  1/2 d^T (J^T J) d + (J^T r)^T d   s.t. bounds on xi + d,  C S_c (xi + d) = 0

with ``J = dr/dxi`` (the Gauss-Newton Hessian, given to sqpmethod as ``hess_lag``), followed by
sqpmethod's line search on its merit function. QP solver (extra option ``qp_solver``):
``'qrqp'`` (CasADi's active-set QP, default) or ``'osqp'`` (operator splitting, tolerances set
to 1e-10). OSQP's ADMM steps are inaccurate on the nearly singular QPs of the rank-deficient
formulations (``full``, ``regularized`` with a tiny lambda): measured on the paper problem,
sqpmethod then makes no progress or ends worse than it started (status ``DIVERGED``, best
iterate returned); use it on ``reduced`` / ``constrained`` / ``bounded``, or use qrqp.
Robust losses are not supported (see :mod:`optcal.solvers.ipopt`).
"""
from __future__ import annotations

from .casadi_nlp import NlpsolSolver
from .status import Status


class SqpSolver(NlpsolSolver):
    """Sequential quadratic programming (``casadi.nlpsol('sqpmethod')``), Gauss-Newton Hessian.

    Extra options (``SolveOptions.extra``)
    --------------------------------------
    qp_solver : {'qrqp', 'osqp'}
        Default 'qrqp'.
    proximal : float
        Hessian ``J^T J + mu I``, ``mu = proximal * mean(diag(J^T J))`` (default 1e-10).

    ``SolveOptions.max_iter`` -> ``max_iter``; ``SolveOptions.tol`` -> ``tol_du`` (stationarity of
    the scaled objective, i.e. relative to the starting gradient; floored at 1e-10) with
    ``tol_pr`` = 1e-10 (linear constraints stay feasible) and ``min_step_size`` = 1e-10 (length
    units). Line search: monotone (``merit_memory`` 1, up to 30 trials; sqpmethod's default
    non-monotone search was measured to cycle on the tightly bounded paper problem).
    Output is silent.
    """

    name = "sqp"
    plugin = "sqpmethod"
    OPTIONS = {"qp_solver": ("qrqp", ("qrqp", "osqp")), "proximal": (1e-10, float)}
    STATUS_MAP = {
        "Solve_Succeeded": Status.CONVERGED,
        "Search_Direction_Becomes_Too_Small": Status.CONVERGED,
        "Maximum_Iterations_Exceeded": Status.MAX_ITERATIONS,
        "Maximum_Iterations_Reached": Status.MAX_ITERATIONS,
        "Infeasible_Problem_Detected": Status.INFEASIBLE,
        "Restoration_Failed": Status.SOLVER_FAILURE,
        "Error_In_Step_Computation": Status.SOLVER_FAILURE,
        "Non_Finite_Objective": Status.DIVERGED,
    }

    def hessian(self, settings):
        return "gauss-newton"

    def plugin_options(self, settings, options):
        qp = settings["qp_solver"]
        if qp == "qrqp":
            qp_opts = {"print_iter": False, "print_header": False, "print_info": False,
                       "error_on_fail": False}
        else:
            qp_opts = {"osqp": {"verbose": False, "eps_abs": 1e-10, "eps_rel": 1e-10, "polish": False,
                                "max_iter": 20000},
                       "error_on_fail": False}
        return {"qpsol": qp, "qpsol_options": qp_opts, "print_time": False, "print_header": False,
                "print_iteration": False, "print_status": False, "max_iter": int(options.max_iter),
                "tol_du": max(float(options.tol), 1e-10), "tol_pr": 1e-10, "min_step_size": 1e-10,
                "max_iter_ls": 30, "merit_memory": 1}
