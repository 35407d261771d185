"""The registry of measurement types: every ``type:`` name resolves to its own type object, the
static imports that editors follow name the same modules, and the types' room stands below the
problem (no import of the campaign machinery, the problem, the analysis or the solvers)."""
from __future__ import annotations

import ast

import pytest

from optcal.measurement_types.base import MeasureType
from optcal.measurement_types.registry import TYPES, measure_type, rotation_rows
from tests.conftest import REPO

ROOM = REPO / "optcal" / "measurement_types"


@pytest.mark.parametrize("name", sorted(TYPES))
def test_every_name_resolves_to_its_type(name):
    mt = measure_type(name)
    assert isinstance(mt, MeasureType) and mt.name == name
    assert measure_type(name) is mt
    assert rotation_rows(name) == (name == "pose")


def test_unknown_type_is_a_key_error():
    with pytest.raises(KeyError):
        measure_type("no-such-type")


def test_the_type_checking_imports_name_every_type_module():
    tree = ast.parse((ROOM / "registry.py").read_text(encoding="utf-8"))
    block = next(n for n in tree.body if isinstance(n, ast.If) and getattr(n.test, "id", None) == "TYPE_CHECKING")
    listed = {f"optcal.measurement_types.{a.name}" for node in block.body if node.module is None for a in node.names}
    assert listed == {path.split(":")[0] for path in TYPES.values()}


@pytest.mark.parametrize("path", sorted(ROOM.glob("*.py")), ids=lambda p: p.name)
def test_the_types_import_nothing_above_them(path):
    above = ("measures", "problem", "analysis", "solvers", "study", "report", "results", "kinds", "cli")
    tree = ast.parse(path.read_text(encoding="utf-8"))
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.level == 2 and node.module:
            assert node.module.split(".")[0] not in above, (path.name, node.module)
