"""The kernel index (optcal.kinematics.codegen): a Function of known origin is loaded from the
library its index entry names, without generating its code; a missing, corrupt or stale entry
takes the full path (code generated, key checked, library rebuilt when needed) and is rewritten."""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from optcal.kinematics import blockmap, codegen, hoist

pytestmark = pytest.mark.skipif(codegen.compiler() is None, reason="no C compiler on this machine (set CC)")


def _fun(scale=2.0, name="idx_probe"):
    x, q = ca.SX.sym("x", 2), ca.SX.sym("q", 3)
    return ca.Function(name, [x, q], [ca.sin(q[0] + x[0]) * scale + x[1] * q[1] * q[2]], ["x", "q"], ["r"])


def _value(fun):
    return float(fun(np.array([0.1, -0.2]), np.array([0.3, 0.4, 0.5])))


def _no_codegen(*args, **kwargs):
    raise AssertionError("code generated although the index names the library")


def test_an_indexed_library_loads_without_generating_code(tmp_path, monkeypatch):
    monkeypatch.setenv("OPTCAL_CACHE", str(tmp_path))
    first = codegen.compiled(codegen.set_identity(_fun(), "probe recipe 1"))
    (index,) = tmp_path.glob("idx_probe_*.index")
    (lib,) = tmp_path.glob("idx_probe_*.so")
    assert index.read_text().strip() == lib.name
    monkeypatch.setattr(codegen.ca, "CodeGenerator", _no_codegen)
    again = codegen.compiled(codegen.set_identity(_fun(), "probe recipe 1"))
    assert _value(again) == _value(first) == _value(_fun())
    with pytest.raises(AssertionError, match="code generated"):  # no identity: the full path
        codegen.compiled(_fun())


@pytest.mark.parametrize("damage", ["garbage", "other library", "library changed", "library gone",
                                    "other signature"])
def test_a_bad_index_entry_takes_the_full_path(tmp_path, monkeypatch, damage):
    monkeypatch.setenv("OPTCAL_CACHE", str(tmp_path))
    fun = codegen.set_identity(_fun(), "probe recipe 2")
    codegen.compiled(fun)
    (index,) = tmp_path.glob("idx_probe_*.index")
    (lib,) = tmp_path.glob("idx_probe_*.so")
    if damage == "garbage":
        index.write_bytes(b"\xff\x00../../etc/passwd")
    elif damage == "other library":  # a checked library of another Function under the same name
        other = codegen.compiled(_fun(scale=3.0))
        assert _value(other) != _value(fun)
        (other_lib,) = set(tmp_path.glob("idx_probe_*.so")) - {lib}
        other_lib.with_name(other_lib.name + ".sha256").unlink()  # never checked: not trusted
        index.write_text(other_lib.name + "\n")
    elif damage == "library changed":
        lib.write_bytes(lib.read_bytes()[:100])
    elif damage == "library gone":
        lib.unlink()
    else:  # a library of another signature
        x = ca.SX.sym("x", 4)
        codegen.compiled(ca.Function("idx_probe", [x], [2 * x]))
        names = {p.name for p in tmp_path.glob("idx_probe_*.so")} - {lib.name}
        index.write_text(names.pop() + "\n")
    fresh = codegen.set_identity(_fun(), "probe recipe 2")
    assert _value(codegen.compiled(fresh)) == _value(_fun())
    assert index.read_text().strip() == lib.name and codegen.library_ok(lib)  # entry and library rebuilt


def test_hoisted_kernels_carry_their_identity_into_the_maps(tmp_path, monkeypatch):
    from optcal.model import ParameterLayout, load_robot
    from optcal.problem.backends import pose_residual_function
    from tests.conftest import ROBOTS

    monkeypatch.setenv("OPTCAL_CACHE", str(tmp_path))
    robot = load_robot(ROBOTS / "zhang2022_6r.yaml")
    f = pose_residual_function(robot, False, False, "position", tuple(ParameterLayout.for_robot(robot).columns),
                               True, transposed=True)
    h = hoist.hoisted(f)
    assert codegen.identity(h.g) is not None and codegen.identity(h.g) == codegen.identity(hoist.hoisted(f).g)
    m8, m4 = blockmap.mapped(h.g, 8, (0,), "vm"), blockmap.mapped(h.g, 4, (0,), "vm")  # the VM maps compiled() gets
    assert None not in (codegen.identity(m8), codegen.identity(m4)) and codegen.identity(m8) != codegen.identity(m4)
    assert codegen.identity(f) is not None  # from the kernel cache (optcal.kinematics.kernel_cache)
    assert codegen.identity(blockmap.mapped(_fun(), 8, (0,), "vm")) is None  # no identity given: none derived
