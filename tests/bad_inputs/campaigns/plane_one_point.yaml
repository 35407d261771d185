blocks:
  - {type: pivot, file: pivot4.csv, point: s0}
  - {type: plane, file: plane_point.csv, plane: table}
