name: corpus-good
robot: ../good/robot.yaml
measure: position
calibration:
  measurements:
    file: ../good/data.csv
    mapping: {joints: [q1, q2, q3, q4, q5, q6], position: [x, x, x], length_unit: mm, joint_unit: deg}
grid:
  - {formulation: reduced, solver: gauss-newton}
iterations: 10
trials: 2
seed: 1
