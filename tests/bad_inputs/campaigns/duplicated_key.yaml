blocks:
  - {type: pivot, file: pivot4.csv, point: s0}
  - {type: pivot, file: pivot4.csv, point: s1, point: s0}
