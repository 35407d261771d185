# FANUC LR Mate 200iD (7 kg, reach 717 mm): standard DH, mm/deg.
# Source of the dimensions: FANUC "LR Mate 200iD" data sheet (reach 717 mm) and the joint
#   origins of the ROS-Industrial fanuc_lrmate200id_support URDF (lrmate200id_macro.xacro):
#   axis 2 330 mm above the mounting face and 50 mm forward of axis 1, axis 2-3 330 mm,
#   axis 4 35 mm above axis 3, axis 3 to wrist centre 335 mm, wrist centre to flange 80 mm.
#   Axis ranges after the data sheet's motion ranges (J1 340, J2 245, J4 380, J5 250, J6 720 deg):
#   J1 +-170, J2 -100..+145, J4 +-190, J5 +-125, J6 +-360 deg. FANUC states J3 in its coupled
#   J2/J3 convention; the DH range of joint 3 below is our choice. Frame assignment is our own.
# Axes 2 and 3 are parallel (alpha2 = 0): the standard DH d2 and d3 are redundant (only
#   d2 + d3 is identifiable), which the `full` formulation must handle (issue 11).
# q here is the DH joint angle, not FANUC's coupled J3 (the DH q3 is J3 relative to J2's arm).
# Link transform: A_i = Trans_z(d_i) Rot_z(theta_i + q_i) Trans_x(a_i) Rot_x(alpha_i).
# At q = 0 the upper arm is vertical, the forearm horizontal (+x); flange at (465, 0, 695) mm.
name: fanuc-lrmate200id
convention: dh
units: {length: mm, angle: deg}
joints:
  - {type: revolute, d: 330, theta: 0,   a: 50,  alpha: -90, limits: [-170, 170]}
  - {type: revolute, d: 0,   theta: -90, a: 330, alpha: 0,   limits: [-100, 145]}
  - {type: revolute, d: 0,   theta: 0,   a: 35,  alpha: -90, limits: [-140, 140]}
  - {type: revolute, d: 335, theta: 0,   a: 0,   alpha: 90,  limits: [-190, 190]}
  - {type: revolute, d: 0,   theta: 0,   a: 0,   alpha: -90, limits: [-125, 125]}
  - {type: revolute, d: 80,  theta: 180, a: 0,   alpha: 0,   limits: [-360, 360]}
