name: corpus-good
robot: ../good/robot.yaml
measure: position
true_errors:
  values: {d1: 0.5, theta2: 0.1, a3: 0.2}
calibration: {count: 30, sampler: uniform, seed: 1}
validation: {count: 10, seed: 2}
noise:
  measurement: {distribution: uniform, half_width: 0.1, unit: mm}
iterations: 10
trials: 2
seed: 1
grid: []
