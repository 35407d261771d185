# One TIAGo Pro session of problems/tiago_pro_mocap.yaml as a single-session real-data problem with the
# models of problems/tiago_mocap.yaml, for benchmarks/bench_coverage.py (docs/uncertainty.md section 3).
name: tiago-pro-0701
kind: real_data
description: TIAGo Pro right arm, one session, position data, the models of tiago_mocap.yaml
robot: ../../problems/data/real/tiago_pro_mocap/tiago_pro_right_arm.urdf
chain: base_footprint:gripper_right_pal_atc_base_link
data: ../../problems/data/real/tiago_pro_mocap/calibration_samples_20260701_0913.csv
mapping: ../../problems/data/real/tiago_pro_mocap/mapping_position.yaml
measures: [position]
initial_frames: hand_eye
iterations: 50
cross_validation: {loo: true, kfold: 5, seed: 0}
models:
  - {label: frames-only, parameters: frames, formulation: full}
  - {label: joint-offsets, parameters: offsets, formulation: reduced}
  - {label: reduced, parameters: all, formulation: reduced}
  - {label: regularized, parameters: all, formulation: regularized, prior: {length: 0.002, angle: 0.01}}
