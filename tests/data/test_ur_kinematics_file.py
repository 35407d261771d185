"""read_ur_kinematics on a bad value: one DataError naming the file, segment and field."""
import pytest

from optcal.data.ur_description import FIELDS, SEGMENTS, read_ur_kinematics
from optcal.errors import DataError


def _write(path, bad_field_value):
    lines = ["kinematics:"]
    for segment, _ in SEGMENTS:
        lines.append(f"  {segment}:")
        for f in FIELDS:
            value = bad_field_value if (segment, f) == ("forearm", "y") else "0.1"
            lines.append(f"    {f}: {value}")
    path.write_text("\n".join(lines) + "\n")


def test_good_file_reads_every_segment(tmp_path):
    p = tmp_path / "k.yaml"
    _write(p, "1e-3")
    kin = read_ur_kinematics(p)
    assert kin["forearm"]["y"] == pytest.approx(1e-3) and kin["wrist_3"]["yaw"] == pytest.approx(0.1)


@pytest.mark.parametrize("value", ["abc", ".nan", "1e400"])
def test_bad_value_names_segment_and_field(tmp_path, value):
    p = tmp_path / "k.yaml"
    _write(p, value)
    with pytest.raises(DataError, match=r"UR kinematics file '.*k\.yaml', field 'kinematics\.forearm\.y'"):
        read_ur_kinematics(p)
