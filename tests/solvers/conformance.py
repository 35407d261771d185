"""Shared fixture problems of the solver conformance suite (run against EVERY registered solver).

The paper robot (Zhang 2022, Table 2) with the paper's true errors (Table 3), 60 noise-free
poses uniform within the limits, position measurements, plus 40 held-out poses.

Two truths are used:

* ``TABLE3``: the paper's errors as given. The redundancy relations of eq. 42 (``d3~ = d2 + d3``,
  ``a5~ = a5 + d6 theta5``, ``alpha5~ = alpha5 - d5/d6``) are exact only to first order: with
  ``alpha2 = 0.05 deg`` the axes z1 and z2 are not exactly parallel, etc. The reduced model
  therefore cannot reproduce these data exactly (best fit ~1e-4 mm) and recovers the
  combinations to ~1e-3 only.
* ``REDUCED_TRUTH``: the same robot expressed in the reduced parametrization: every kept
  parameter set to its combination value of Table 3 (``d3 = 0.62``, ``a5 = 0.5993``,
  ``alpha5 = -0.0518 deg`` ...), the redundant ones 0. The reduced model contains this robot,
  so an exact solver must recover every combination to round-off: the acceptance tolerances
  (1e-6 on the combinations, 1e-6 mm on held-out positions) apply here.

A solver joins the suite by being registered (:func:`optcal.solvers.solver_names`).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..conftest import REPO

PAPER_ROBOT = REPO / "yaml_robots" / "zhang2022_6r.yaml"
N_POSES = 60
N_HELD_OUT = 40
SEED, SEED_HELD_OUT = 2022, 7

# paper Table 3, file units (mm, deg)
TABLE3 = {"d": (0.50, 0.15, 0.47, 1.10, 0.24, 0.32), "theta": (0.07, 0.12, 0.11, 0.09, 0.04, 0.10),
          "a": (0.22, 0.35, 0.52, 0.45, 0.54, 0.05), "alpha": (0.08, 0.05, 0.02, 0.05, 0.11, 0.10)}

COMBINATION_TOL = 1e-6     # identifiable combinations, file units
HELD_OUT_TOL = 1e-6        # held-out position error, mm
NEAR_TOL = 1e-3            # regularized (small lambda) / bounded (loose) vs reduced
SMALL_LAMBDA = 1e-10
LOOSE_BOUND = 10.0         # mm / deg, far beyond every error


def table3_file_units(layout) -> np.ndarray:
    """Table 3 errors in the layout's order, file units, ``(n,)``."""
    from optcal.model import split_name

    out = []
    for name in layout.names:
        kind, joint = split_name(name)
        out.append(TABLE3[kind][joint - 1])
    return np.array(out)


@dataclass(frozen=True, eq=False)
class PaperCase:
    """Everything the conformance tests need about the paper problem."""

    robot: object
    layout: object
    analysis: object
    dp_table3: np.ndarray          # internal units, (24,)
    dp_reduced_truth: np.ndarray   # internal units, (24,)
    data_table3: object            # MeasurementSet
    data_reduced: object
    held_out_table3: object
    held_out_reduced: object
    true_combinations: dict        # {kept: value (file units)}, same for both truths

    def problem(self, formulation="reduced", truth="reduced", backend="casadi", **kwargs):
        from optcal.problem import CalibrationProblem, Formulation

        f = formulation if isinstance(formulation, Formulation) else Formulation(formulation, **kwargs)
        data = self.data_reduced if truth == "reduced" else self.data_table3
        return CalibrationProblem(self.layout, data, "position", f, backend=backend, analysis=self.analysis)

    def held_out(self, truth="reduced"):
        return self.held_out_reduced if truth == "reduced" else self.held_out_table3


@lru_cache(maxsize=1)
def paper_case() -> PaperCase:
    from optcal.analysis.numeric import identifiability
    from optcal.data import simulate_measurements
    from optcal.kinematics.sampling import uniform_poses
    from optcal.model import ParameterLayout, load_robot

    robot = load_robot(PAPER_ROBOT)
    layout = ParameterLayout.for_robot(robot)
    Q = uniform_poses(robot, N_POSES, SEED)
    Qh = uniform_poses(robot, N_HELD_OUT, SEED_HELD_OUT)
    an = identifiability(layout, "position", Q=Q)
    dp3 = layout.from_file(table3_file_units(layout))
    comb = an.combination @ dp3                      # internal units, (rank,)
    dp_red = np.zeros(layout.n)
    dp_red[layout.indices(an.kept)] = comb
    f = layout.file_factors()[layout.indices(an.kept)]
    true_comb = {k: float(v) for k, v in zip(an.kept, comb * f)}
    return PaperCase(robot, layout, an, dp3, dp_red,
                     simulate_measurements(layout, Q, dp3, rotations=True),
                     simulate_measurements(layout, Q, dp_red, rotations=True),
                     simulate_measurements(layout, Qh, dp3, rotations=True),
                     simulate_measurements(layout, Qh, dp_red, rotations=True), true_comb)


def combination_error(result, expected: dict) -> float:
    """Largest |identified - expected| over the identifiable combinations (file units)."""
    return max(abs(result.combinations[k] - v) for k, v in expected.items())


def held_out_error(result, held_out) -> float:
    """Largest held-out position error (robot length unit) of the calibrated model."""
    from optcal.problem.statistics import residual_stats

    return residual_stats(result.layout, result.dp, held_out).max


def supports(solver_cls, kind: str) -> bool:
    return kind in solver_cls.supports
