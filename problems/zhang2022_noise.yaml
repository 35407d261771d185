# Zhang, Guo & Li, IEEE Access 2022, section V.C (with random noise): Figures 9-10, Table 5.
#   Same robot, true errors and protocol as zhang2022_noise_free.yaml, plus
#   joint noise uniform in [-0.0001, 0.0001] rad on every commanded joint and position
#   measurement noise uniform in [-0.3, 0.3] mm per axis.
# The paper reports the mean validation error going from 4.31 mm to 0.88 mm with
#   non-redundant identification and growing with full-parameter identification (pinv solver).
# optcal, 1000 trials (`optcal run problems/zhang2022_noise.yaml -o out --trials 1000`): mean
#   validation error 4.40 +- 0.11 mm before, 0.098 +- 0.017 mm after (p95 0.127 mm) for every
#   entry below. The default paper solver linearizes once at the nominal robot, so its full-
#   parameter fit does not grow; re-linearized at every iterate (entry full-relinearized in
#   zhang2022_solvers.yaml and noise_sweep.yaml) the pseudo-inverse amplifies the noise and the
#   mean error grows to ~1e5 mm, as the paper's Figure 9 shows. That entry is left out here to
#   keep this file's Monte Carlo fast (benchmarks/bench_study.py).
# The all-solver comparison is problems/zhang2022_solvers.yaml.
name: zhang2022-noise
description: "Paper section V.C, Figures 9-10 and Table 5 (60 poses, joint and measurement noise)"
robot: ../yaml_robots/zhang2022_6r.yaml
measure: position
true_errors:
  values:   # paper Table 3, robot file units (mm, deg)
    d1: 0.50
    d2: 0.15
    d3: 0.47
    d4: 1.10
    d5: 0.24
    d6: 0.32
    theta1: 0.07
    theta2: 0.12
    theta3: 0.11
    theta4: 0.09
    theta5: 0.04
    theta6: 0.10
    a1: 0.22
    a2: 0.35
    a3: 0.52
    a4: 0.45
    a5: 0.54
    a6: 0.05
    alpha1: 0.08
    alpha2: 0.05
    alpha3: 0.02
    alpha4: 0.05
    alpha5: 0.11
    alpha6: 0.10
calibration: {count: 60, sampler: uniform, seed: 2022}
validation: {count: 60, seed: 2023}
noise:
  joint: {distribution: uniform, half_width: 0.0001, unit: rad}
  measurement: {distribution: uniform, half_width: [0.3, 0.3, 0.3], unit: mm}
grid:
  - {formulation: full, solver: paper}
  - {formulation: reduced, solver: [paper, gauss-newton]}   # levenberg-marquardt and the rest: zhang2022_solvers.yaml
iterations: 10
tolerance: 1.0e-6   # relative step; 1e-9 changes the errors by < 1e-9 mm and costs ~1.5 more iterations
backend: auto   # generated C when a compiler works, else numpy (chosen once, reported in results.json)
trials: 20
seed: 2022
reference:   # the paper's figures (section V.C), robot length unit
  paper_mean_error_before_mm: 4.31
  paper_mean_error_after_non_redundant_mm: 0.88
