"""The measurement-row limit is stated once, on the vectorized and on the row-by-row path, and a
file the vectorized reader parsed is not read a second time to say so."""
import pytest

from optcal.data import csv_io
from optcal.errors import DataError
from optcal.model import load_robot

from ..conftest import ROBOTS

HEADER = "q1,q2,q3,q4,q5,q6,x,y,z\n"
ROW = "0,0,0,0,0,0,1,2,3\n"


@pytest.fixture
def robot():
    return load_robot(ROBOTS / "zhang2022_6r.yaml")


def test_fast_path_states_the_limit_without_rereading(tmp_path, monkeypatch, robot):
    path = tmp_path / "m.csv"
    path.write_text(HEADER + ROW * 6)
    monkeypatch.setattr(csv_io, "MAX_MEASUREMENTS", 5)

    def no_second_read(p):
        raise AssertionError("the file was read again row by row")

    monkeypatch.setattr(csv_io, "read_measurement_rows", no_second_read)
    with pytest.raises(DataError, match=r"measurement file '.*m\.csv': 6 data rows, at most 5$"):
        csv_io.read_measurements_csv(path, robot)


def test_row_by_row_path_states_the_same_limit(tmp_path, monkeypatch, robot):
    path = tmp_path / "m.csv"
    path.write_text(HEADER + '"0",0,0,0,0,0,1,2,3\n' * 6)  # quotes: not the vectorized reader's
    monkeypatch.setattr(csv_io, "MAX_MEASUREMENTS", 5)
    with pytest.raises(DataError, match=r"measurement file '.*m\.csv': 6 data rows, at most 5$"):
        csv_io.read_measurements_csv(path, robot)
