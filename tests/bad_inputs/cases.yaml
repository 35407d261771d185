# The bad-input corpus (issue 7): every case is a file in this folder and the fragment of the
# one-line message optcal must print. The test (tests/cli/test_bad_inputs.py) runs every command
# that reads that kind of file on it (templates below) and checks: exit status 2, one stderr
# line naming the file and holding the fragment, no traceback, no output created or changed.
# Paths are relative to this folder; {file} is the case's file, {out} a fresh output folder
# that already holds the file 'existing' (which must stay unchanged). {problem_naming_robot} and
# {problem_naming_mapping} are a problem file (good/problem.yaml) written for the case that names
# the case's file as its robot or as the column mapping of its measurements (issue 12: robot and
# mapping files are read by 'run' too).
commands:
  robot:
    info: [info, "{file}"]
    analyze: [analyze, "{file}", --poses, "60"]
    identify: [identify, "{file}", good/data.csv, -o, "{out}/existing"]
    design: [design, "{file}", --count, "25", --candidates, "200", -o, "{out}/existing"]
    export-urdf: [export-urdf, "{file}", -o, "{out}/existing"]
    convert: [convert, "{file}", --to, urdf, -o, "{out}/existing"]
    ur-import: [ur-import, good/ur.conf, --nominal, "{file}", -o, "{out}/existing"]
    run: [run, "{problem_naming_robot}", -o, "{out}/study", --quiet]
  urdf_chain:  # a valid URDF, a bad --chain
    info: [info, "{file}", --chain, "a:nowhere"]
    analyze: [analyze, "{file}", --chain, "a:nowhere", --poses, "60"]
    identify: [identify, "{file}", good/data.csv, --chain, "a:nowhere", -o, "{out}/existing"]
    design: [design, "{file}", --chain, "a:nowhere", --count, "25", --candidates, "200", -o, "{out}/existing"]
    compensate: [compensate, "{file}", "{file}", good/data.csv, --chain, "a:nowhere", -o, "{out}/existing"]
  csv:
    identify: [identify, good/robot.yaml, "{file}", -o, "{out}/existing", --json]
  mapping:
    identify: [identify, good/robot.yaml, good/data.csv, --mapping, "{file}", -o, "{out}/existing"]
    run: [run, "{problem_naming_mapping}", -o, "{out}/study", --quiet]
  validate:  # held-out measurements (identify --validate) are read like the calibration data
    identify: [identify, good/robot.yaml, good/data.csv, --validate, "{file}", -o, "{out}/existing", --json]
  ur:
    ur-import: [ur-import, "{file}", --nominal, ../../yaml_robots/ur10e.yaml, -o, "{out}/existing", --json]
  problem:
    run: [run, "{file}", -o, "{out}/study", --quiet]
  campaign:  # campaign files (issue 19): several measurement blocks in one fit
    identify: [identify, good/robot.yaml, "{file}", -o, "{out}/existing"]
    analyze: [analyze, good/robot.yaml, "{file}"]
  sessions_one:  # identify A.csv B.csv --sessions (issue 20): one robot, one frame per file
    identify: [identify, good/robot.yaml, "{file}", --sessions, -o, "{out}/existing"]
  sessions:
    identify: [identify, good/robot.yaml, good/data.csv, "{file}", --sessions, -o, "{out}/existing", --json]
  trials:  # ISO 9283 trials files (optcal accuracy, issue 21): one line naming the file and the row
    accuracy: [accuracy, good/robot.yaml, "{file}", --report, "{out}/report"]
cases:
  robot:
    robots/malformed_yaml.yaml: "line 3: malformed YAML"
    robots/missing_units.yaml: "field 'units': missing"
    robots/missing_angle_unit.yaml: "field 'units.angle': missing (deg or rad)"
    robots/unknown_length_unit.yaml: "field 'units.length': expected one of mm, m, got 'inch'"
    robots/unknown_convention.yaml: "field 'convention': expected one of dh, mdh, urdf, got 'denavit'"
    robots/non_numeric_alpha.yaml: "joint 2, field 'alpha': expected a finite number, got 'zero'"
    robots/nan_d4.yaml: "joint 4, field 'd': expected a finite number, got nan"
    robots/inf_a3.yaml: "joint 3, field 'a': expected a finite number, got inf"
    robots/huge_d1.yaml: "joint 1, field 'd': |1e+12| is larger than 1e+09; check the units"
    robots/inverted_limits_j3.yaml: "joint 3, field 'limits': lower limit 60 is above upper limit -60"
    robots/limits_one_value.yaml: "joint 1, field 'limits': expected [lo, hi], got [-180]"
    robots/zero_joints.yaml: "field 'joints': expected a non-empty list of joints, got []"
    robots/unknown_joint_key_j6.yaml: "joint 6, field 'gamma': unknown key (allowed: type, d, theta, a, alpha, beta, limits)"
    robots/unknown_top_key.yaml: "field 'colour': unknown key (allowed: name, convention, units, joints, base, tool)"
    robots/duplicated_key.yaml: "malformed YAML (duplicated key 'name')"
    robots/bad_joint_type_j4.yaml: "joint 4, field 'type': expected one of revolute, prismatic, got 'spherical'"
    robots/missing_theta_j5.yaml: "joint 5, field 'theta': missing"
    robots/python_tag.yaml: "malformed YAML (could not determine a constructor"
    robots/bad_tool_frame.yaml: "field 'tool.xyz': expected a list of 3 numbers, got [0, 0]"
    # issue 12: YAML 1.1 number forms, alias bombs, nesting, huge integers, keys, units
    robots/octal_d1.yaml: "field 'joints[1].d': '0615' is a YAML 1.1 octal number (397)"
    robots/sexagesimal_theta2.yaml: "field 'joints[2].theta': '-1:30' is a YAML 1.1 sexagesimal number (-90)"
    robots/underscore_a2.yaml: "field 'joints[2].a': '7_05' is a YAML 1.1 number with '_'"
    robots/billion_laughs.yaml: "aliases expand to more than 100000 values"
    robots/deep_nesting.yaml: "nested deeper than 64 levels"
    robots/huge_integer_d4.yaml: "field 'joints[4].d': integer of 5000 digits"
    robots/mixed_key_types.yaml: "field 'units': key '1' is not a string"
    robots/recursive_alias.yaml: "recursive alias"
    robots/duplicated_joint_key_j3.yaml: "malformed YAML (duplicated key 'a')"
    robots/metres_holding_mm.yaml: "field 'units.length': the link lengths add up to 2295 m, more than 100 m"
    robots/not_utf8.yaml: "cannot read (not UTF-8 text"
    robots/joint_origin_zero_axis.yaml: "joint 1, field 'axis': zero axis"
    robots/joint_origin_continuous_text_j1.yaml: "joint 1, field 'continuous': expected true or false, got 'yes'"
    robots/joint_origin_duplicate_name.yaml: "joint 2, field 'name': joint name 'joint_1' is used twice"
    urdf/malformed.urdf: "line 20: malformed XML (mismatched tag)"
    urdf/branching.urdf: "the tree below 'a' has 2 leaf links (c, d); give tip_link (--chain BASE_LINK:TIP_LINK)"
    urdf/nan_origin.urdf: "joint 'j1', field 'origin.xyz': expected 3 finite numbers, got '0 nan 0.1'"
    urdf/inf_limit.urdf: "joint 'j1', field 'limit.upper': expected a finite number, got 'inf'"
    urdf/doctype.urdf: "line 2: a DOCTYPE or ENTITY declaration is not allowed in a URDF"
    urdf/zero_axis.urdf: "joint 'j1', field 'axis.xyz': expected a non-zero direction"
    urdf/missing_limit.urdf: "joint 'j1', field 'limit': missing (required for revolute joints)"
    urdf/floating_joint.urdf: "joint 'j2', field 'type': 'floating' is not supported in a serial chain"
  urdf_chain:
    good/two_joint.urdf: "no link named 'nowhere' (links: a, b, c)"
  robot_locked:  # a valid file, but no calibration can identify a joint that never moves
    robots/locked_joint_j5.yaml: "joint 5, field 'limits': the joint never moves"
  csv:
    csv/missing_column_z.csv: "column 'z': missing column"
    csv/too_few_joints.csv: "column 'q6': missing column"
    csv/nan_row3_q2.csv: "row 3, column 'q2': expected a finite number, got 'nan'"
    csv/empty_cell_row5_x.csv: "row 5, column 'x': expected a finite number, got ''"
    csv/text_cell_row2_y.csv: "row 2, column 'y': expected a finite number, got 'abc'"
    csv/inf_row8_z.csv: "row 8, column 'z': expected a finite number, got 'inf'"
    # issue 12 review: forms Python's float takes and no data file means
    csv/underscore_number_row3_x.csv: "row 3, column 'x': expected a finite number, got '1_203.5'"
    csv/arabic_digits_row2_q1.csv: "row 2, column 'q1': expected a finite number, got '\u0661\u0662'"
    csv/short_row4.csv: "row 4: 5 fields, the header has 9"
    csv/long_row6.csv: "row 6: 11 fields, the header has 9"
    csv/joint_out_of_limits_row7_q3.csv: "row 7, column 'q3': joint 3 value 75 deg is outside the limits [-60, 60] deg"
    csv/header_only.csv: "no data rows"
    csv/empty.csv: "empty file (a header row is required)"
    csv/duplicate_column.csv: "column 'x': duplicate column in the header"
    csv/positions_in_metres.csv: "measured positions are 0.001 times the model's"
    csv/quaternion_not_unit_row3.csv: "row 3, column 'qw': quaternion norm 0.905538514 is not 1"
    csv/one_pose.csv: "1 poses x 3 position rows = 3 equations < 19 identifiable combinations (of 24 parameters)"
    csv/not_utf8.csv: "cannot read (not UTF-8 text"
  mapping:
    mappings/missing_column.yaml: "column 'zz': missing column named by the column mapping"
    mappings/no_units.yaml: "field 'length_unit': required (units are declared, never guessed)"
    mappings/bad_orientation_kind.yaml: "field 'orientation_kind': expected one of rpy, rotvec, quaternion, got 'euler'"
    mappings/wrong_joint_count.yaml: "field 'joints': 5 columns, robot 't' has 6 joints"
    mappings/repeated_position.yaml: "field 'position': column 'x' is named twice"
    mappings/duplicate_joint_columns.yaml: "field 'joints': column 'q2' is named twice"
    mappings/joint_as_position.yaml: "field 'position': column 'x' is named twice (also in 'joints')"
    mappings/duplicated_key.yaml: "malformed YAML (duplicated key 'length_unit')"
    mappings/octal_unit.yaml: "field 'joint_unit': '010' is a YAML 1.1 octal number (8)"
    mappings/joint_column_not_a_name.yaml: "field 'joints[3]': expected a non-empty single-line string, got 3"
    mappings/billion_laughs.yaml: "aliases expand to more than 100000 values"
  validate:
    csv/missing_column_z.csv: "column 'z': missing column"
    csv/nan_row3_q2.csv: "row 3, column 'q2': expected a finite number, got 'nan'"
    csv/joint_out_of_limits_row7_q3.csv: "row 7, column 'q3': joint 3 value 75 deg is outside the limits [-60, 60] deg"
  ur:
    ur/truncated.conf: "field 'delta_a': missing in section [mounting]"
    ur/delta_a_five_values.conf: "line 4, field 'delta_a': 5 values, but delta_theta has 6"
    ur/non_numeric_theta.conf: "line 3, field 'delta_theta[2]': expected a finite number, got 'abc'"
    ur/missing_section.conf: "missing section [mounting]"
    ur/missing_delta_d.conf: "field 'delta_d': missing in section [mounting]"
    ur/nan_delta_d.conf: "line 5, field 'delta_d[1]': expected a finite number, got 'nan'"
    ur/underscore_delta_a.conf: "line 4, field 'delta_a[1]': expected a finite number, got '2_0e-05'"
    ur/malformed.conf: "missing section [mounting]"
    ur/huge_delta_d.conf: "line 5, field 'delta_d[1]': |4e+12| is larger than 10000"
    ur/status_not_integer.conf: "line 7, field 'calibration_status': expected an integer, got 'linearised'"
    ur/not_utf8.conf: "cannot read (not UTF-8 text"
    ur/delta_d_km_arm.conf: "+ deltas is not a valid robot (field 'units.length': the link lengths add up to 4001.78 m"
  problem:
    problems/malformed_yaml.yaml: "line 4: malformed YAML"
    problems/python_tag.yaml: "malformed YAML (could not determine a constructor"
    problems/missing_robot_file.yaml: "field 'robot': file not found: 'nowhere.yaml'"
    problems/unknown_key.yaml: "field 'colour': unknown key"
    problems/missing_grid.yaml: "field 'grid': missing"
    problems/bad_measure.yaml: "field 'measure': expected one of position, pose, got 'velocity'"
    problems/negative_noise.yaml: "field 'noise.measurement.half_width': expected a number >= 0, got -0.1"
    problems/bad_noise_unit.yaml: "field 'noise.measurement.unit': expected one of mm, m, got 'inch'"
    problems/unknown_solver.yaml: "field 'grid[1].solver': expected one of paper, gauss-newton"
    problems/unknown_formulation.yaml: "field 'grid[1].formulation': expected one of full, reduced"
    problems/unsupported_pair.yaml: "solver 'paper' does not support the bounded formulation"
    problems/unknown_parameter.yaml: "field 'true_errors.values.theta9': unknown key"
    problems/zero_trials.yaml: "field 'trials': expected an integer from 1 to 100000, got 0"
    problems/count_text.yaml: "field 'calibration.count': expected an integer, got 'thirty'"
    problems/unknown_params.yaml: "field 'params': unknown parameter 'd9'"
    problems/fix_not_names.yaml: "field 'fix': expected a name list (all, offsets, frames or NAME,...), got 3"
    problems/params_frames_no_frame.yaml: "field 'params': 'frames' selects nothing"
    problems/too_few_poses.yaml: "field 'calibration.count': 3 poses x 3 position rows = 9 equations < 19 identifiable combinations (of 24 parameters) of the reduced formulation"
    problems/octal_seed.yaml: "field 'seed': '0615' is a YAML 1.1 octal number (397)"
    problems/sexagesimal_count.yaml: "field 'calibration.count': '1:30' is a YAML 1.1 sexagesimal number (90)"
    problems/huge_integer_seed.yaml: "field 'seed': integer of 5000 digits"
    problems/deep_nesting.yaml: "nested deeper than 64 levels"
    problems/billion_laughs.yaml: "aliases expand to more than 100000 values"
    problems/mixed_option_keys.yaml: "field 'grid[1].options': key '1' is not a string"
    problems/unknown_grid_option.yaml: "field 'grid[1].options.rcondd': unknown option of solver 'gauss-newton'"
    problems/huge_noise.yaml: "field 'noise.measurement.half_width': |1e+308| is larger than 1e+09"
    problems/huge_lambda.yaml: "field 'grid[1].lambda': |1e+308| is larger than 1e+09"
    problems/huge_trials.yaml: "field 'trials': expected an integer from 1 to 100000, got 1000000000"
    problems/huge_candidates.yaml: "field 'calibration.candidates': expected an integer from 30 to 200000"
    problems/repeated_mapping_columns.yaml: "field 'position': column 'x' is named twice"
    problems/empty_grid.yaml: "field 'grid': expected a non-empty list of {formulation, solver} entries, got []"
    problems/keep_not_a_list.yaml: "field 'keep': expected a non-empty list of parameter names, got 'd1'"
    problems/options_not_a_mapping.yaml: "field 'grid[1].options': expected a mapping, got 5"
    problems/real_joint_side.yaml: "field 'sessions[0].joint_side': expected motor or link (the side of the joint encoders), got 'both'"
  campaign:
    campaigns/unknown_type.yaml: "block 2, field 'type': unknown block type 'laser'"
    campaigns/pivot_one_row.yaml: "1 rows, a pivot block needs at least 2"
    campaigns/distance_unknown_point.yaml: "field 'between': unknown point 's9'"
    campaigns/plane_three_rows.yaml: "3 rows, a plane block needs at least 4"
    campaigns/empty_cell.yaml: "row 2, column 'y', block 1 (position)"
    campaigns/marker_column_missing.yaml: "column 'z_m2', block 1 (markers)"
    campaigns/determines_nothing.yaml: "determines none of the selected parameters"
    campaigns/missing_on_pivot.yaml: "field 'missing': a pivot block has no optional readings"
    campaigns/session_not_a_name.yaml: "block 1 (position), field 'session': expected a name (letters, digits, _), got 'day 1'"
    campaigns/session_pivot_only.yaml: "block 2 (pivot), field 'session': session 'B' has no frame to find"
    campaigns/session_collinear.yaml: "session 'B' has 3 points, all on one line: its base frame cannot be found"
    campaigns/joint_side_unknown.yaml: "block 1 (position), field 'joint_side': expected motor or link (the side of the joint encoders), got 'encoder'"
    campaigns/joint_side_mixed.yaml: "block 2 (position), field 'joint_side': session 'A' has motor joints in an earlier block"
    # an unknown plane its rows do not span; campaign files that cannot be read (identify as analyze)
    campaigns/plane_on_a_line.yaml: "block 1 (plane), field 'file': the 6 rows of plane 'table' have their tool points on one line: an unknown plane needs points that span it"
    campaigns/plane_one_point.yaml: "block 2 (plane), field 'file': the 6 rows of plane 'table' have their tool points all at one point"
    campaigns/duplicated_key.yaml: "line 3: malformed YAML (duplicated key 'point')"
    campaigns/empty.yaml: "not a campaign file (an empty file"
    campaigns/top_level_list.yaml: "not a campaign file (a top-level list"
    campaigns/robot_given_as_data.yaml: "looks like a robot file, not a campaign file or a measurement CSV; are the arguments swapped?"
  sessions_one:
    sessions/one_file.csv: "option --sessions: needs two or more measurement files"
  sessions:
    sessions/two_points.csv: "session 'two_points' has 2 points: its base frame cannot be found"
    sessions/text_cell_row1_y.csv: "row 1, column 'y'"
  trials:
    trials/measured_once_row5.csv: "row 5, column 'pose': pose 'P3' is measured once; pose repeatability needs at least 2 cycles"
    trials/missing_pose_cycle2_row3.csv: "row 3, column 'cycle': cycle 2 has 1 of the 2 poses, pose 'P2' is missing"
    trials/inconsistent_command_row5_q2.csv: "row 5, column 'q2': pose 'P1' is commanded with joint 2 = 0.5 deg here and 0 deg in row 1"
    trials/missing_command_row3_q4.csv: "row 3, column 'q4': expected a finite number, got ''"
    trials/text_cell_row3_y.csv: "row 3, column 'y': expected a finite number, got 'abc'"
    trials/empty_pose_row2.csv: "row 2, column 'pose': empty pose id"
    trials/bad_cycle_row4.csv: "row 4, column 'cycle': expected an integer, got 'two'"
    trials/twice_in_cycle_row4.csv: "row 4, column 'pose': pose 'P1' is measured twice in cycle 2 (rows 3 and 4)"
    trials/no_cycle_column.csv: "column 'cycle': missing column"
