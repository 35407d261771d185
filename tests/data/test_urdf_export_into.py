"""export_into reads the original once: a BOM survives byte for byte, a non-UTF-8 file is one
DataError naming it."""
import pytest

from optcal.data.urdf import robot_to_urdf
from optcal.data.urdf_patch import export_into
from optcal.errors import DataError
from optcal.model import ParameterLayout, load_robot

from ..conftest import ROBOTS


@pytest.fixture
def urdf(tmp_path):
    path = tmp_path / "r.urdf"
    path.write_bytes(b"\xef\xbb\xbf" + robot_to_urdf(load_robot(ROBOTS / "zhang2022_6r.yaml")).encode())
    return path


def test_uncalibrated_export_keeps_the_bom(urdf):
    nominal = load_robot(urdf)
    data, report = export_into(nominal, urdf)
    assert report["changed"] == [] and data == urdf.read_bytes()


def test_calibrated_export_keeps_the_bom_and_matches(urdf):
    nominal = load_robot(urdf)
    layout = ParameterLayout.for_robot(nominal)
    data, report = export_into(layout.apply([1e-4] * layout.n), urdf)
    assert data.startswith(b"\xef\xbb\xbf") and report["changed"] and report["max_position_diff"] < 1e-9


def test_non_utf8_original_is_one_error(urdf):
    nominal = load_robot(urdf)
    urdf.write_bytes(urdf.read_bytes().replace(b"<robot", b"<!-- \xff --><robot", 1))
    with pytest.raises(DataError, match=r"^URDF file '.*r\.urdf': cannot read \(not UTF-8 text: byte \d+\)$"):
        export_into(nominal, urdf)
