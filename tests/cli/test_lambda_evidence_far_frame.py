"""The default lambda (``evidence``) with a measurement frame metres away and rotated and a tool
the start only guesses: linearized at the closed-form start alone, the evidence took the start's
misfit for noise (sigma 19 mm against 0.05 mm) and chose a lambda that left 1.9 mm residuals;
re-estimated at the fit (MacKay's iteration, :func:`optcal.cli.identify_fit._evidence`) the fit
reaches the noise."""
from __future__ import annotations

import json

import numpy as np

from optcal.cli import main
from optcal.data.csv_io import write_measurements_csv
from optcal.data.simulation import simulate_measurements
from optcal.kinematics.sampling import uniform_poses
from optcal.model import ParameterLayout, load_robot
from tests.conftest import ROBOTS

NOISE = 0.05  # mm per coordinate


def test_evidence_lambda_reaches_the_noise_with_a_far_rotated_frame(tmp_path, capsys):
    robot = load_robot(ROBOTS / "abb_irb140.yaml")
    layout = ParameterLayout.for_robot(robot, base=True, tool=True)
    rng = np.random.default_rng(3)
    L = robot.characteristic_length()
    dp = np.array([0.0 if n.startswith(("base", "tool")) else rng.normal(0, 5e-4 * L if n[0] in "ad" else 1e-3)
                   for n in layout.names])
    frames = {"base_x": 6250.0, "base_y": -1500.0, "base_z": 800.0, "base_roll": 0.35, "base_yaw": 0.7,
              "tool_x": 30.0, "tool_z": 120.0}
    for name, value in frames.items():
        dp[layout.names.index(name)] = value
    ms = simulate_measurements(layout, uniform_poses(robot, 50, np.random.default_rng(1)), dp, rotations=False,
                               position_noise=NOISE, seed=11)
    data = tmp_path / "train.csv"
    write_measurements_csv(data, robot, ms)
    code = main(["identify", str(ROBOTS / "abb_irb140.yaml"), str(data), "--base", "--tool",
                 "--formulation", "regularized", "-o", str(tmp_path / "cal.yaml"), "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert code == 0 and doc["status"] == "converged"
    assert doc["residual"]["rms"] < 2 * NOISE * np.sqrt(3), doc["residual"]
