"""Issue 22 item 9 on the shipped real data: ``identify --formulation regularized`` with its default
lambda (``--lambda evidence``) is no worse than frames only in leave-one-out (``--cv loo``: the
lambda chosen again on every training fold). The UR10e camera set (23 poses, position and pose
fits) and the TIAGo motion-capture set (34 poses); benchmarks/loo_cli_defaults.py has all five
sets. Slow (each leave-one-out refits 23-34 times)."""
from __future__ import annotations

import json

import pytest
import yaml

from optcal.cli import main

from ..conftest import REPO, SHARED_REAL


def _mapping(tmp_path, problem):
    path = tmp_path / "mapping.yaml"
    path.write_text(yaml.safe_dump(yaml.safe_load((REPO / "problems" / problem).read_text())["mapping"]))
    return path


def _loo(capsys, tmp_path, argv):
    code = main([str(a) for a in ["identify", *argv, "-o", tmp_path / "cal.yaml", "--cv", "loo", "--json",
                                   "--keep-best"]])
    out = capsys.readouterr()
    assert code == 0, out.err
    doc = json.loads(out.out)
    return doc["cross_validation"]["position"]["rms"], doc


CASES = {
    "ur10e-position": ("ur10e_camera.yaml", ["position"]),
    "ur10e-pose": ("ur10e_camera.yaml", ["pose"]),
    "tiago-position": ("tiago_mocap.yaml", ["position"]),
}


@pytest.mark.slow
@pytest.mark.parametrize("case", sorted(CASES))
def test_default_lambda_is_no_worse_than_frames_only(capsys, tmp_path, case):
    problem, (measure,) = CASES[case]
    mapping = _mapping(tmp_path, problem)
    if problem.startswith("ur10e"):
        base = [REPO / "yaml_robots" / "ur10e.yaml", SHARED_REAL / "ur10_camera" / "calibration.csv"]
    else:
        tiago = SHARED_REAL / "tiago_mocap"
        base = [tiago / "tiago_48_schunk.urdf", tiago / "qualysis_base_hand_calibration.csv", "--chain",
                "base_footprint:wrist_ft_tool_link", "--limit-margin", "0.001"]
    base += ["--mapping", mapping, "--base", "--tool", "--measure", measure]
    frames, _ = _loo(capsys, tmp_path, base + ["--params", "frames"])
    default, doc = _loo(capsys, tmp_path, base + ["--formulation", "regularized"])
    assert "lambda_evidence" in doc
    print(f"\n{case}: LOO position RMS default {default * 1e3:.3f} mm, frames only {frames * 1e3:.3f} mm")
    assert default <= frames * (1 + 1e-9)
