"""Interior point back end ``ipopt`` (CasADi ``nlpsol('ipopt')``); the NLP it solves, its Hessian
options and history are described in :mod:`optcal.solvers.casadi_nlp`.
"""
from __future__ import annotations

from .casadi_nlp import NlpsolSolver, cached_nlpsol
from .status import Status

__all__ = ["IpoptSolver", "cached_nlpsol"]


class IpoptSolver(NlpsolSolver):
    """Interior point (Ipopt via ``casadi.nlpsol('ipopt')``) on the scaled NLS.

    Extra options (``SolveOptions.extra``)
    --------------------------------------
    hessian : {'gauss-newton', 'exact'}
        Default 'gauss-newton' (see the module docstring).
    acceptable_tol : float
        Ipopt's ``acceptable_tol`` (default 1e-9).
    proximal : float
        Gauss-Newton Hessian ``J^T J + mu I``, ``mu = proximal * mean(diag(J^T J))`` (default
        1e-10; keeps the Hessian definite on the rank-deficient formulations).

    ``SolveOptions.max_iter`` -> ``ipopt.max_iter``; ``SolveOptions.tol`` -> ``ipopt.tol``
    (floored at 1e-10; on the objective scaled by :func:`objective_scale`). Output is silent
    (``print_level 0``, ``print_time false``). Bounds are kept exact (``bound_relax_factor 0``).
    Lagrange multipliers are returned in ``Result.stats['lam_x']`` (internal units; positive
    where an upper bound is active, negative at a lower bound) and ``['lam_g']``.
    """

    name = "ipopt"
    plugin = "ipopt"
    OPTIONS = {"hessian": ("gauss-newton", ("gauss-newton", "exact")), "acceptable_tol": (1e-9, float),
               "proximal": (1e-10, float)}
    STATUS_MAP = {
        "Solve_Succeeded": Status.CONVERGED,
        "Solved_To_Acceptable_Level": Status.CONVERGED,
        "Search_Direction_Becomes_Too_Small": Status.CONVERGED,
        "Feasible_Point_Found": Status.CONVERGED,
        "Maximum_Iterations_Exceeded": Status.MAX_ITERATIONS,
        "Maximum_CpuTime_Exceeded": Status.TIME_LIMIT,
        "Maximum_WallTime_Exceeded": Status.TIME_LIMIT,
        "Infeasible_Problem_Detected": Status.INFEASIBLE,
        "Not_Enough_Degrees_Of_Freedom": Status.INFEASIBLE,
        "Diverging_Iterates": Status.DIVERGED,
        "Restoration_Failed": Status.SOLVER_FAILURE,
        "Error_In_Step_Computation": Status.SOLVER_FAILURE,
        "Invalid_Number_Detected": Status.SOLVER_FAILURE,
        "User_Requested_Stop": Status.SOLVER_FAILURE,
        "Internal_Error": Status.SOLVER_FAILURE,
        "Insufficient_Memory": Status.SOLVER_FAILURE,
        "Invalid_Option": Status.SOLVER_FAILURE,
        "Unrecoverable_Exception": Status.SOLVER_FAILURE,
    }

    def hessian(self, settings):
        return settings["hessian"]

    def plugin_options(self, settings, options):
        return {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes",
                "ipopt.max_iter": int(options.max_iter), "ipopt.tol": max(float(options.tol), 1e-10),
                "ipopt.acceptable_tol": settings["acceptable_tol"], "ipopt.bound_relax_factor": 0.0,
                "ipopt.hessian_approximation": "exact", "ipopt.nlp_scaling_method": "none"}
