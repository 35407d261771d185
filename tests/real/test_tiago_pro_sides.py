"""The three TIAGo Pro days in one campaign (docs/sessions.md, "With the joint sides"): the
documented ``identify`` converges and hands its calibration over. Its ``arm_right_2_joint``
offset of -2.3 deg is above the 2 deg plausibility line: a warning, not a refusal (docs/spec.md
"identify exit status"), since real joints carry offsets of a few degrees."""
from __future__ import annotations

import json

import pytest

from optcal.cli import main
from tests.conftest import REPO

DATA = REPO / "problems" / "data" / "real" / "tiago_pro_mocap"


@pytest.mark.slow
def test_the_documented_three_day_campaign_is_handed_over_with_a_warning(tmp_path, capsys):
    out = tmp_path / "cal.yaml"
    code = main(["identify", str(DATA / "tiago_pro_right_arm.urdf"), str(DATA / "tiago_pro_sides.yaml"), "--tool",
                 "--chain", "base_footprint:gripper_right_pal_atc_base_link", "--params", "offsets",
                 "--max-iter", "2000", "-o", str(out), "--json"])
    captured = capsys.readouterr()
    doc = json.loads(captured.out)
    assert code == 0 and doc["status"] == "converged" and doc["trusted"] and out.is_file(), captured.err
    (flag,) = [w for w in doc["warnings"] if w.startswith("implausible joint errors")]
    assert "arm_right_2_joint.offset" in flag and flag in captured.err
    assert doc["residual"]["rms"] < 0.02  # in-sample, m (docs/sessions.md: 5-11 mm per day)
