"""The calibration problem and its formulations.

* :class:`CalibrationProblem` (:mod:`.calibration`): residual, Jacobian, bounds, constraints,
  regularization and the symbolic CasADi model of one identification task;
* :class:`Formulation` (:mod:`.formulation`): full / reduced / constrained / regularized /
  bounded, robust loss;
* :mod:`.frame_start`: closed-form base/tool start (``frame_start.frame_start``), used by every
  problem;
* :mod:`.robust`: IRLS weights; :mod:`.statistics`: residual statistics, combinations, std;
* :mod:`.casadi_model`: the data-parametric CasADi NLS model for nlpsol-based solvers;
* ``lambda_choice.choose_lambda(problem, method) -> float`` (GCV / L-curve, separate module):
  called by :class:`CalibrationProblem` when ``Formulation(lam='gcv'|'lcurve')``; it receives the
  same problem with ``lam = 0`` (use :meth:`CalibrationProblem.with_lambda` to try values);
* :mod:`.noise` (stated noise, the ``local_minimum`` test), :mod:`.variance_components`
  (position / rotation weighting from the residuals), :mod:`.plausibility` (implausible joint
  errors, parameters at bounds), :mod:`.diagnostics` (what the data cannot determine).
"""
from .calibration import CalibrationProblem
from .formulation import KINDS, LOSSES, Formulation
from .frame_start import FrameStart
from .noise import NoiseModel
from .robust import irls_weights, robust_cost
from .statistics import ResidualStats, residual_stats
from .variance_components import VarianceComponents, solve_weighted

__all__ = ["KINDS", "LOSSES", "CalibrationProblem", "Formulation", "FrameStart", "NoiseModel",
           "ResidualStats", "VarianceComponents", "irls_weights", "residual_stats", "robust_cost",
           "solve_weighted"]
