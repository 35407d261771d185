"""A simulation study on a URDF robot (issue 15: studies do not ask which description they got)."""
from __future__ import annotations

import yaml

from optcal.study.schema import load_problem

from ..conftest import SHARED_REAL

DOC = {
    "name": "ur10e-urdf-sim",
    "robot": str(SHARED_REAL / "ur10_camera" / "ur10_robot.urdf"),
    "chain": "base_link:tool0",
    "measure": "pose",
    "true_errors": {"random": {"length": {"distribution": "normal", "sigma": 0.0005},
                               "angle": {"distribution": "normal", "sigma": 0.002},
                               "offset": {"distribution": "normal", "sigma": 0.001}}},
    "calibration": {"count": 40, "seed": 1},
    "validation": {"count": 40, "seed": 2},
    "grid": [{"formulation": "reduced", "solver": "gauss-newton"}],
    "iterations": 20,
    "trials": 2,
    "seed": 3,
}


def test_urdf_simulation_study(tmp_path):
    from optcal.study.runner import run_study

    path = tmp_path / "p.yaml"
    path.write_text(yaml.safe_dump(DOC))
    spec = load_problem(path)
    assert spec.layout.names[0] == "shoulder_pan_joint.x" and spec.robot.convention == "urdf"
    offsets = [d for n, d in zip(spec.layout.names, spec.true_errors.random) if n.endswith(".offset")]
    assert all(d is not None and d.spread[0] == 0.001 for d in offsets)  # 'offset' kind, radians
    results, _ = run_study(spec, tmp_path / "out")
    entry = results["entries"][0]
    assert entry["status"] == {"converged": 2}
    assert entry["before"]["mean"] > 1e-3 and entry["after"]["max"] < 1e-9  # noise-free: exact recovery
    assert results["rank"] == 26  # 30 - the 4 tool directions the last joint origin cannot hold
