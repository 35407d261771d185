blocks:
  - {type: plane, file: plane_line.csv, plane: table}
