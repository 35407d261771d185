"""The defaults of a calibration, in one place (issue 22 item 7): the command line, the Python API
(:func:`calibrate`) and the study files take them from here. It stands above the problem and the
back ends whose defaults it names (``optcal.solvers`` imports ``optcal.problem``, never the other way).

* **formulation** (:data:`DEFAULT_FORMULATION`): ``reduced``;
* **solver per formulation** (:data:`DEFAULT_SOLVER`, :func:`solver_help` for the command line): Gauss-Newton for the unconstrained and
  equality-constrained least-squares kinds (it supports robust losses by IRLS), Clarabel for
  ``bounded`` (the box-constrained subproblem is a convex QP; cvxpy and Clarabel are
  dependencies of optcal, imported only when a convex solve runs);
* **rotation weighting** of pose data (:data:`ROTATION_WEIGHTING`): the rotation rows weighted by
  the ratio of the position and rotation noise, estimated from the fit's own residuals by
  variance-component estimation unless both sigmas are stated
  (:func:`optcal.problem.variance_components.solve_weighted`). A bare
  :class:`~optcal.problem.CalibrationProblem` solved once weights one radian as the characteristic
  length ``L``, which over-weights a camera's rotations (the API and the command line gave
  different answers on the same pose data, issue 22); :func:`calibrate` and
  :func:`solve_with_defaults` apply the estimated ratio, and ``optcal identify`` calls them;
* **lambda of the regularized formulation** (:data:`DEFAULT_LAMBDA`): the maximum of the
  marginal (restricted) likelihood of the linearized model, frames only unless the likelihood
  ratio test of "no joint errors" rejects at 5 % (:mod:`optcal.problem.lambda_evidence`), or the
  MAP weight of stated tolerances (``--prior``, :func:`optcal.problem.lambda_choice.prior_scaling`);
  ``--lambda cv`` cross-validates instead (:func:`optcal.problem.lambda_choice.cross_validated_lambda`).
"""
from __future__ import annotations

# two packages whose names load on first use: importing this module loads no solver, so that
# ``optcal identify --help`` can read the defaults below
from .. import problem as _problem, solvers as _solvers
from ..errors import ProblemError
from ..problem.formulation import Formulation

DEFAULT_FORMULATION = "reduced"
"""Formulation kind of ``optcal identify`` and of a study model that names none."""
DEFAULT_SOLVER = {"full": "gauss-newton", "reduced": "gauss-newton", "constrained": "gauss-newton",
                  "regularized": "gauss-newton", "bounded": "clarabel"}
"""Default solver of each formulation kind."""
ROTATION_WEIGHTING = "estimated"
"""Pose data: rotation rows weighted by the estimated noise ratio (variance-component estimation)."""
DEFAULT_LAMBDA = "evidence"
"""Regularized without a lambda: type-II maximum likelihood, tested against frames only (issue 22 item 9)."""


def solver_help() -> str:
    """The defaults of :data:`DEFAULT_SOLVER` in words, for ``--solver``'s help."""
    by_solver: dict[str, list[str]] = {}
    for kind, name in DEFAULT_SOLVER.items():
        by_solver.setdefault(name, []).append(kind)
    return "; ".join(f"{name} for {', '.join(kinds)}" for name, kinds in by_solver.items())


def default_solver(kind: str, robust: bool = False) -> str:
    """The default solver name of formulation ``kind`` (ProblemError when it cannot run it).

    Raises
    ------
    ProblemError
        Unknown kind, or the default solver is not installed (a broken installation: it is a
        dependency) or does not support the robust loss.
    """
    if kind not in DEFAULT_SOLVER:
        raise ProblemError(f"formulation {kind!r}: expected one of {', '.join(DEFAULT_SOLVER)}")
    name = DEFAULT_SOLVER[kind]
    cls = _solvers.solver_class(name)
    if robust and not cls.robust:
        raise ProblemError(f"solver '{name}' (the default of {kind}) does not take a robust loss; give a solver")
    if not cls.available():
        raise ProblemError(f"solver '{name}' (the default of {kind}) is not installed; it is a dependency of "
                           f"optcal: reinstall optcal (pip install optcal)")
    return name


def calibrate(layout, measurements, measure: str = "position", formulation=None, *, solver=None,
              noise=None, options=None, **problem_options):
    """Calibrate with optcal's defaults (this module): the same fit as ``optcal identify``.

    Parameters
    ----------
    layout : ParameterLayout
    measurements : MeasurementSet
    measure : {'position', 'pose'}
    formulation : Formulation or str, optional
        Default :data:`DEFAULT_FORMULATION`.
    solver : str, optional
        Default :func:`default_solver` of the formulation.
    noise : NoiseModel, optional
        Stated sigmas (None: estimated).
    options : dict, optional
        Solver options (``max_iter``, ``validation``, ...).
    **problem_options
        Passed to :class:`~optcal.problem.CalibrationProblem` (``backend``, ``start``, ...).

    Returns
    -------
    result : Result
    problem : CalibrationProblem
        The final (re-weighted) problem.
    components : VarianceComponents
        The noise behind the weighting.
    """
    if formulation is None:
        formulation = Formulation(DEFAULT_FORMULATION)
    elif isinstance(formulation, str):
        formulation = Formulation(formulation)
    problem = _problem.CalibrationProblem(layout, measurements, measure, formulation, noise=noise, **problem_options)
    return solve_with_defaults(problem, solver, options)


def solve_with_defaults(problem, solver: str | None = None, options=None):
    """Solve ``problem`` with the default solver of its formulation (or ``solver``) and the
    default rotation weighting; returns ``(result, final problem, VarianceComponents)`` as
    :func:`calibrate`."""
    f = problem.formulation
    backend = _solvers.get_solver(solver or default_solver(f.kind, f.is_robust))
    backend.check(problem)
    opts = dict(options or {})
    return _problem.solve_weighted(problem, lambda p, x0: backend.solve(p, opts if x0 is None else {**opts, "x0": x0}))
