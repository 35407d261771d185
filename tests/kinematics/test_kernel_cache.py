"""The kernel cache (optcal.kinematics.kernel_cache): built Functions are read back by a later call
without building, evaluate and generate code exactly as the built ones, and carry one identity;
a damaged entry is rebuilt; the key covers the arguments, exactly, and the code that builds."""
from __future__ import annotations

import dataclasses
import sys

import casadi as ca
import numpy as np
import pytest

from optcal.kinematics import blockmap, codegen, kernel_cache
from optcal.kinematics.symbolic import RobotKinematics
from optcal.model import ParameterLayout, load_robot
from optcal.problem import backends
from tests.conftest import REPO, ROBOTS


@pytest.fixture
def robot():
    return load_robot(ROBOTS / "zhang2022_6r.yaml")


def _build(scale=2.0):
    x, q = ca.SX.sym("x", 2), ca.SX.sym("q", 3)
    f = ca.Function("kc_probe", [x, q], [ca.sin(q[0] + x[0]) * scale + x[1] * q[1] * q[2]], ["x", "q"], ["r"],
                    {"cse": True})
    return {"f": f}


def _never():
    raise AssertionError("built although cached")


def _code(fun) -> str:
    gen = ca.CodeGenerator("k.c", {"with_header": False})
    gen.add(fun)
    return gen.dump()


def test_canonical_text_is_exact_and_skips_uncompared_fields(robot):
    text = kernel_cache.canonical(robot)
    assert text == kernel_cache.canonical(robot.replace(source="elsewhere.yaml"))  # compare=False: not part of it
    joint = robot.joints[0]
    nudged = robot.replace(joints=(dataclasses.replace(joint, d=np.nextafter(joint.d, np.inf)),) + robot.joints[1:])
    assert kernel_cache.canonical(nudged) != text  # one ulp
    assert kernel_cache.canonical((np.int64(3), 3.0, None, True)) == "(3,0x1.8000000000000p+1,None,True)"
    with pytest.raises(TypeError):
        kernel_cache.canonical(np.zeros(2))


def test_an_entry_is_read_back_without_building_and_equals_the_built_function(tmp_path, monkeypatch):
    monkeypatch.setenv("OPTCAL_CACHE", str(tmp_path))
    built = kernel_cache.cached_functions("probe", ("a", 1), _build)["f"]
    (entry,) = tmp_path.glob("probe_*.kernel")
    read = kernel_cache.cached_functions("probe", ("a", 1), _never)["f"]
    args = (np.array([0.1, -0.2]), np.array([0.3, 0.4, 0.5]))
    assert float(read(*args)) == float(built(*args)) == float(_build()["f"](*args))
    assert _code(read) == _code(built)  # the compiled library of one serves the other
    assert codegen.identity(read) == codegen.identity(built) is not None
    other = kernel_cache.cached_functions("probe", ("a", 2), lambda: _build(3.0))["f"]  # other arguments: other entry
    assert codegen.identity(other) != codegen.identity(built) and len(list(tmp_path.glob("probe_*.kernel"))) == 2
    assert entry.read_text().startswith(kernel_cache.FORMAT)


@pytest.mark.parametrize("damage", ["cut short", "body changed", "other key", "empty"])
def test_a_damaged_entry_is_rebuilt(tmp_path, monkeypatch, damage):
    monkeypatch.setenv("OPTCAL_CACHE", str(tmp_path))
    kernel_cache.cached_functions("probe", ("b",), _build)
    (entry,) = tmp_path.glob("probe_*.kernel")
    text = entry.read_text()
    head, body = text.split("\n", 1)
    if damage == "cut short":
        entry.write_text(text[: len(text) // 2])
    elif damage == "body changed":  # one character inside the serialized Function: the checksum catches it
        k = len(body) // 2
        entry.write_text(head + "\n" + body[:k] + ("A" if body[k] != "A" else "B") + body[k + 1:])
    elif damage == "other key":
        fmt, key, digest = head.split()
        entry.write_text(" ".join((fmt, key[::-1], digest)) + "\n" + body)
    else:
        entry.write_text("")
    calls = []

    def build():
        calls.append(1)
        return _build()

    fun = kernel_cache.cached_functions("probe", ("b",), build)["f"]
    assert calls == [1] and entry.read_text() == text  # rebuilt and written anew
    assert float(fun(np.array([0.1, -0.2]), np.array([0.3, 0.4, 0.5]))) == float(
        _build()["f"](np.array([0.1, -0.2]), np.array([0.3, 0.4, 0.5])))


def test_the_key_covers_the_building_code(tmp_path, monkeypatch):
    monkeypatch.setenv("OPTCAL_CACHE", str(tmp_path))
    kernel_cache.cached_functions("probe", ("c",), _build)
    monkeypatch.setattr(kernel_cache, "_digest", lambda name: "changed source")
    calls = []
    kernel_cache.cached_functions("probe", ("c",), lambda: calls.append(1) or _build())
    assert calls == [1] and len(list(tmp_path.glob("probe_*.kernel"))) == 2


def test_uncacheable_arguments_or_unreadable_sources_are_built_every_time(tmp_path, monkeypatch):
    monkeypatch.setenv("OPTCAL_CACHE", str(tmp_path))
    calls = []
    kernel_cache.cached_functions("probe", (np.zeros(2),), lambda: calls.append(1) or _build())

    def unreadable(name):
        raise OSError("no source")

    monkeypatch.setattr(kernel_cache, "_digest", unreadable)
    funs = kernel_cache.cached_functions("probe", ("d",), lambda: calls.append(1) or _build())
    assert calls == [1, 1] and not list(tmp_path.glob("*.kernel")) and codegen.identity(funs["f"]) is None


def test_kinematics_read_from_the_cache_build_no_symbolic_graph(robot, tmp_path, monkeypatch):
    monkeypatch.setenv("OPTCAL_CACHE", str(tmp_path))
    monkeypatch.setattr(blockmap, "_engine", ["vm"])  # no compile into the fresh cache
    first = RobotKinematics(robot)
    Q = np.linspace(-1.0, 1.0, 5 * robot.n_joints).reshape(5, -1)
    p = ParameterLayout.for_robot(robot).nominal_kinematic
    want = first.position_jacobian(Q, p), first.fk(Q, p)
    again = RobotKinematics(robot)  # a new object: what a later process sees
    got = again.position_jacobian(Q, p), again.fk(Q, p)
    assert "_sx" not in again.__dict__  # read, not built
    assert all(np.array_equal(a, b) for a, b in zip(want, got))


def test_a_read_residual_kernel_generates_the_code_of_the_built_one(robot, tmp_path, monkeypatch):
    """The hoisted per-pose residual read from the cache is the built one: the same generated C (so
    the same compiled library) and the same values."""
    monkeypatch.setenv("OPTCAL_CACHE", str(tmp_path))
    cols = tuple(ParameterLayout.for_robot(robot).columns)
    backends.pose_residual_function.cache_clear()
    backends.hoisted_pose_function.cache_clear()
    built = backends.hoisted_pose_function(robot, False, False, "position", cols, True)
    backends.pose_residual_function.cache_clear()
    backends.hoisted_pose_function.cache_clear()
    monkeypatch.setattr(backends, "hoisted", lambda f: pytest.fail("rewritten although cached"))
    read = backends.hoisted_pose_function(robot, False, False, "position", cols, True)
    assert read is not built and _code(read.g) == _code(built.g) and _code(read.pre) == _code(built.pre)
    assert codegen.identity(read.g) == codegen.identity(built.g) is not None


def _optcal_code_run_by(fn) -> set:
    """The optcal source files whose functions run during ``fn()`` (traced; not what a module's
    import runs: its body, class bodies)."""
    seen = set()

    def tracer(frame, event, arg):
        if event == "call" and "<module>" not in (frame.f_code.co_name, frame.f_back and frame.f_back.f_code.co_name):
            seen.add(frame.f_code.co_filename)

    old = sys.getprofile()
    sys.setprofile(tracer)
    try:
        fn()
    finally:
        sys.setprofile(old)
    root = str(REPO / "optcal")
    return {f for f in seen if f.startswith(root)}


@pytest.mark.parametrize("name,measure", [("zhang2022_6r.yaml", "position"), ("ur10e.yaml", "pose")])
def test_the_key_names_every_module_whose_code_builds_the_functions(tmp_path, monkeypatch, name, measure):
    """Every optcal module that runs while a Function is built is in the key's sources (a new helper
    module must be added to SOURCES or to the caller's ``modules``)."""
    monkeypatch.setenv("OPTCAL_CACHE", str(tmp_path))
    robot = load_robot(ROBOTS / name)
    layout = ParameterLayout.for_robot(robot, base=True, tool=True)
    cols = tuple(layout.columns)
    backends.pose_residual_function.cache_clear()
    backends.hoisted_pose_function.cache_clear()

    def build_all():
        kin = RobotKinematics(robot, True, True)
        kin.fk_function, kin.pos_jac_function, kin.jac_function
        backends.hoisted_pose_function(robot, True, True, measure, cols, True)
        backends.pose_residual_function(robot, True, True, measure, cols, False)

    ran = _optcal_code_run_by(build_all)
    folders = {str(REPO / "optcal" / pkg.split(".")[1]) for pkg in kernel_cache.SOURCES if pkg.count(".") == 1}
    covered = {sys.modules[m].__file__ for m in ("optcal.problem.backends", kernel_cache.__name__)
               + tuple(kernel_cache.SOURCES)}
    outside = {f for f in ran - covered if not any(f.startswith(d + "/") for d in folders)}
    # the measure registry gives only the data width, which is in the key itself; the cache writes its entry
    allowed = {"registry.py", "position.py", "pose.py", "base.py", "io_atomic.py", "lazy.py"}
    assert {f.rsplit("/", 1)[1] for f in outside} <= allowed, outside
