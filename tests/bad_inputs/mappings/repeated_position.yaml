joints: [q1, q2, q3, q4, q5, q6]
position: [x, x, x]
length_unit: mm
joint_unit: deg
