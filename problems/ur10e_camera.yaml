# A UR10e measured with a camera: 23 full poses of a checkerboard frame on the flange, in the
# camera frame (metres, URDF/pinocchio RPY radians), joints in radians.
#   Data: data/real/ur10_camera/calibration.csv (figaroh-examples @ c0b5c7f, Apache-2.0;
#   read SOURCE.txt there). The example calls the robot UR10, its URDF carries UR10e dimensions.
# Model: T_camera_board(q) = Base * A_1..A_6 (UR10e DH, yaml_robots/ur10e.yaml) * Tool; base and
#   tool frames always calibrated, starting from the closed-form hand-eye solution.
# Reference figures (SOURCE.txt, measured outside optcal): frames only 3.46 mm RMS in-sample,
#   4.18 mm RMS leave-one-out; FIGAROH full_params (30 parameters) 2.99 mm in-sample,
#   4.14 mm RMS leave-one-out; FIGAROH joint_offset 4.08 mm leave-one-out.
# Run: optcal run problems/ur10e_camera.yaml -o out/ur10e_camera   (docs/real_data.md)
name: ur10e-camera
kind: real_data
description: >
  UR10e + RealSense camera and checkerboard (figaroh-examples ur10 data, 23 poses): base frame +
  tool frame + DH errors, position and pose fits, judged by leave-one-out and 5-fold held-out errors.
robot: ../yaml_robots/ur10e.yaml
data: data/real/ur10_camera/calibration.csv
mapping:                 # the file's own layout, declared (optcal.data.csv_io)
  joints: [shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint]
  position: [x1, y1, z1]
  orientation: [phix1, phiy1, phiz1]
  orientation_kind: rpy    # figaroh: pin.rpy.rpyToMatrix = Rz(yaw) Ry(pitch) Rx(roll), as URDF
  orientation_unit: rad
  length_unit: m
  joint_unit: rad
measures: [position, pose]
initial_frames: hand_eye
rotation_scale: auto
iterations: 50
cross_validation: {loo: true, kfold: 5, seed: 0}
models:
  - {label: frames-only, parameters: frames, formulation: full}
  - {label: joint-offsets, parameters: offsets, formulation: reduced}
  - {label: reduced, parameters: all, formulation: reduced}
  # MAP with a Gaussian prior on each DH error; sigmas from three other UR arms' factory
  # calibrations (ur_factory_deltas/robot_{A,B,C}.conf imported by optcal ur-import): their
  # corrections have RMS 0.32 mm (lengths) and 2.8 mrad (angles), rounded up here.
  - {label: regularized, parameters: all, formulation: regularized,
     prior: {length: 0.0005, angle: 0.003}}
  # the same prior knowledge as hard bounds: 1.5 x the largest factory correction
  # (1.02 mm, 13.5 mrad), rounded up.
  - {label: bounded, parameters: all, formulation: bounded, solver: ipopt,
     bounds: {length: 0.0015, angle: 0.02}}
  - {label: robust, parameters: all, formulation: reduced, loss: huber, loss_scale: 0.005}
reference:
  frames_only_in_sample: 0.00346
  frames_only_loo: 0.00418
  peer_in_sample: 0.00299
  peer_loo: 0.00414
  peer_joint_offset_loo: 0.00408
