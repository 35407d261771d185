joints: [q1, q2, 3, q4, q5, q6]
position: [x, y, z]
length_unit: mm
joint_unit: deg
