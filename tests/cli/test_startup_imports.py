"""Simple commands load only what they need (no CasADi, scipy or matplotlib), the lazy package
attributes resolve to the real objects, and the numpy paths the simple commands now use agree
with CasADi. Not timed: benchmarks/bench_startup.py measures the times."""
from __future__ import annotations

import ast
import dataclasses
import importlib
import pkgutil
import json
import subprocess
import sys

import numpy as np
import pytest

from optcal.cli import COMMANDS
from tests.conftest import REPO, ROBOTS, SHARED_REAL, GOOD, robot_files

NUMERICS = ("casadi", "scipy", "matplotlib")
URDF_CHAINS = [(SHARED_REAL / "ur10_camera" / "ur10_robot.urdf", "base_link:wrist_3_link"),
               (SHARED_REAL / "tiago_mocap" / "tiago_48_schunk.urdf", "base_footprint:wrist_ft_tool_link"),
               (GOOD / "two_joint.urdf", None)]
INFO_ARGVS = ([["info", str(p)] for p in robot_files()]
              + [["info", str(p)] + (["--chain", c] if c else []) for p, c in URDF_CHAINS])
PROBE = """import json, sys
from optcal.cli import main
codes = []
for argv in json.loads(sys.argv[1]):
    try:
        codes.append(main(argv))
    except SystemExit as exc:
        codes.append(exc.code)
print(json.dumps({"codes": codes, "modules": sorted(sys.modules)}))
"""


def _run_cli(argvs) -> tuple[list, set]:
    """Exit codes of ``main(argv)`` for every argv, run one after another in one fresh process, and
    the modules loaded at the end."""
    done = subprocess.run([sys.executable, "-P", "-c", PROBE, json.dumps(argvs)], cwd=REPO, capture_output=True,
                          text=True, timeout=120, env={"PYTHONPATH": str(REPO), "OPENBLAS_NUM_THREADS": "1"})
    assert done.returncode == 0, done.stderr
    out = json.loads(done.stdout.splitlines()[-1])
    return out["codes"], set(out["modules"])


def test_info_on_every_catalog_robot_and_urdf_loads_no_numerics():
    codes, modules = _run_cli(INFO_ARGVS)
    assert codes == [0] * len(INFO_ARGVS)
    assert not modules & set(NUMERICS), sorted(modules & set(NUMERICS))


@pytest.mark.parametrize("argv", [["--help"]] + [[name, "--help"] for name in COMMANDS])
def test_help_loads_no_numerics(argv):
    codes, modules = _run_cli([argv])
    assert codes == [0]
    assert not modules & set(NUMERICS), sorted(modules & set(NUMERICS))


def test_run_help_does_not_load_the_study_runner():
    _, modules = _run_cli([["run", "--help"]])
    assert "optcal.cli.run_args" in modules
    assert not {"optcal.cli.run", "optcal.study.runner", "numpy"} & modules


def test_convert_loads_no_numerics(tmp_path):
    out = tmp_path / "ur10e_urdf.yaml"
    codes, modules = _run_cli([["convert", str(ROBOTS / "ur10e.yaml"), "--to", "urdf", "-o", str(out)]])
    assert codes == [0] and "joints" in out.read_text()
    assert not modules & set(NUMERICS), sorted(modules & set(NUMERICS))


def test_export_urdf_loads_no_numerics(tmp_path):
    out = tmp_path / "ur10e.urdf"
    codes, modules = _run_cli([["export-urdf", str(ROBOTS / "ur10e.yaml"), "-o", str(out)]])
    assert codes == [0] and out.read_text().startswith("<?xml")
    assert not modules & set(NUMERICS)


def test_identify_without_a_convex_solve_loads_no_convex_package(tmp_path):
    """cvxpy, Clarabel and OSQP are dependencies (issue 22 item 13) but imported only when a convex
    solve runs: a Gauss-Newton identify does not load them, a bounded one (clarabel) does."""
    from optcal.data import write_measurements_csv

    from ..solvers.conformance import PAPER_ROBOT, paper_case

    data = tmp_path / "d.csv"
    write_measurements_csv(data, paper_case().robot, paper_case().data_reduced)
    argv = ["identify", str(PAPER_ROBOT), str(data), "-o", str(tmp_path / "c.yaml")]
    codes, modules = _run_cli([argv])
    assert codes == [0] and "optcal.solvers.gauss_newton" in modules
    assert not modules & {"cvxpy", "clarabel", "osqp"}, sorted(modules & {"cvxpy", "clarabel", "osqp"})
    codes, modules = _run_cli([argv + ["--formulation", "bounded", "--bound", "10"]])
    assert codes == [0] and "clarabel" in modules


def test_numpy_only_kinematics_does_not_load_casadi():
    code = ("import sys\nfrom optcal.kinematics import matrix_to_rpy, vectorized, finite_diff, paper_model\n"
            "import optcal.model, optcal.data.urdf, optcal.data.ur_description, optcal.study.executors\n"
            "assert 'casadi' not in sys.modules, 'casadi loaded'\n"
            "from optcal.kinematics import sx_transforms\n"
            "assert 'casadi' in sys.modules")
    done = subprocess.run([sys.executable, "-P", "-c", code], cwd=REPO, capture_output=True, text=True,
                          timeout=60, env={"PYTHONPATH": str(REPO)})
    assert done.returncode == 0, done.stderr


@pytest.mark.parametrize("package", ["optcal", "optcal.kinematics", "optcal.model", "optcal.data", "optcal.study", "optcal.problem", "optcal.solvers",
                                     "optcal.measures", "optcal.measurement_types"])
def test_lazy_names_resolve_to_their_submodule_objects(package):
    pkg = importlib.import_module(package)
    assert pkg.__all__ and set(pkg.__all__) <= set(dir(pkg))
    for name in pkg.__all__:
        value = getattr(pkg, name)
        if name == "__version__":
            continue
        home = importlib.import_module(value.__module__) if hasattr(value, "__module__") else None
        if home is not None and hasattr(home, name):
            assert getattr(home, name) is value, (package, name)
    with pytest.raises(AttributeError):
        pkg.no_such_name  # noqa: B018


@pytest.mark.parametrize("package", ["optcal", "optcal.kinematics", "optcal.model", "optcal.data", "optcal.study", "optcal.problem", "optcal.solvers",
                                     "optcal.measures", "optcal.measurement_types"])
def test_no_lazy_name_is_also_a_submodule(package):
    """Importing submodule ``pkg.x`` sets the package attribute ``x`` to the module, so a lazy name
    ``x`` of another module would silently turn into that module."""
    pkg = importlib.import_module(package)
    submodules = {m.name for m in pkgutil.iter_modules(pkg.__path__)}
    assert not submodules & set(pkg.__all__), (package, sorted(submodules & set(pkg.__all__)))


def test_the_type_checking_imports_name_every_command_module():
    """``optcal.cli`` imports its command modules under ``TYPE_CHECKING`` (editors and type checkers
    follow them; nothing is imported at run time): exactly the modules of :data:`COMMANDS`."""
    tree = ast.parse((REPO / "optcal" / "cli" / "__init__.py").read_text(encoding="utf-8"))
    block = next(n for n in tree.body if isinstance(n, ast.If) and getattr(n.test, "id", None) == "TYPE_CHECKING")
    listed = {f"optcal.cli.{a.name}" for node in block.body for a in node.names}
    assert listed == {m for cmd in COMMANDS.values() for m in (cmd.options, cmd.work)}


def test_commands_have_options_and_work():
    from optcal.cli import COMMANDS, _help_text, build_parser

    for name, cmd in COMMANDS.items():
        options = importlib.import_module(cmd.options)
        assert options.HELP == _help_text(cmd.options) and callable(options.add_arguments), name
        assert callable(cmd.run_function()), name
    help_text = build_parser().format_help()
    assert all(name in help_text for name in COMMANDS)


@pytest.mark.parametrize("robot_path,chain", [(p, None) for p in robot_files()] + URDF_CHAINS,
                         ids=lambda v: getattr(v, "name", str(v)))
def test_info_fk_equals_the_casadi_fk(robot_path, chain):
    """``optcal info``'s numpy forward kinematics against CasADi's, base and tool included."""
    from optcal.cli.info import robot_info
    from optcal.kinematics import kinematics_for, rpy_to_matrix
    from optcal.model import load_robot

    robot = load_robot(robot_path, chain)
    info = robot_info(robot, base=True, tool=True)
    kin = kinematics_for(robot)
    from optcal.model import kinematic_vector

    for pose in info["fk"].values():
        q = np.array([v / robot.joint_factor(i) for i, v in enumerate(pose["q"])])
        T = kin.fk(q[None, :], kinematic_vector(robot))[0]
        L = robot.characteristic_length()
        assert np.allclose(pose["T_base_tool"], T, rtol=0.0, atol=1e-12 * max(L, 1.0))
        R = rpy_to_matrix(np.array(pose["rpy"]) / robot.angle_factor)
        assert np.allclose(R, T[:3, :3], atol=1e-12)


def test_urdf_difference_sees_a_changed_robot():
    """The numpy-FK ``urdf_difference`` is 0 for a robot's own URDF and the size of a change."""
    from optcal.data.urdf import robot_to_urdf, urdf_difference
    from optcal.model.urdf_chain import parse_urdf_chain
    from optcal.model import load_robot

    robot = load_robot(ROBOTS / "ur10e.yaml")
    chain = parse_urdf_chain(robot_to_urdf(robot), "x.urdf", "base_link", "flange")
    dpos, drot = urdf_difference(robot, chain)
    assert dpos < 1e-12 and drot < 1e-12
    joints = list(robot.joints)
    joints[0] = dataclasses.replace(joints[0], d=joints[0].d + 0.001)
    moved = dataclasses.replace(robot, joints=tuple(joints))
    dpos, drot = urdf_difference(moved, chain)
    assert dpos == pytest.approx(0.001, rel=1e-9) and drot < 1e-12


MY_MODULES = ["optcal/__init__.py", "optcal/lazy.py", "optcal/io_read.py", "optcal/io_yaml.py",
              "optcal/io_atomic.py", "optcal/transforms.py", "optcal/problem/variance_components.py",
              "optcal/problem/compensation.py",
              *[f"optcal/cli/{m}.py" for m in ("__init__", "info", "run", "run_args", "robot_output", "export_urdf",
                                                "ur_import", "ur_import_args")],
              *[f"optcal/kinematics/{m}.py" for m in ("__init__", "sx_transforms", "joint_origin",
                                                       "paper_model", "vectorized", "sampling", "finite_diff")],
              *[f"optcal/model/{m}.py" for m in ("__init__", "robot", "urdf_robot", "urdf_chain")],
              *[f"optcal/data/{m}.py" for m in ("__init__", "urdf", "urdf_patch", "ur_description")]]


@pytest.mark.parametrize("path", MY_MODULES)
def test_no_function_local_imports_of_optcal(path):
    """optcal's own modules are imported at the top; a module ``__getattr__`` (PEP 562) is the one
    place that imports on demand (issue 13)."""
    tree = ast.parse((REPO / path).read_text(encoding="utf-8"))
    local = []
    for fn in ast.walk(tree):
        if not isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)) or fn.name == "__getattr__":
            continue
        for node in ast.walk(fn):
            if isinstance(node, ast.ImportFrom) and (node.level > 0 or (node.module or "").startswith("optcal")):
                local.append(f"line {node.lineno}: from {'.' * node.level}{node.module or ''}")
            elif isinstance(node, ast.Import) and any(a.name.split(".")[0] in ("optcal", *NUMERICS, "numpy")
                                                      for a in node.names):
                local.append(f"line {node.lineno}: import {', '.join(a.name for a in node.names)}")
    assert not local, local


ALL_MODULES = sorted(str(p.relative_to(REPO)) for p in (REPO / "optcal").rglob("*.py"))


@pytest.mark.parametrize("path", ALL_MODULES)
def test_no_module_imports_optcal_inside_a_function(path):
    """Every optcal module imports optcal's own modules at its top (issue 13): a function-local
    import would hide an import cycle; optional third-party packages (matplotlib, dask, cvxpy,
    clarabel, tqdm) may still be imported where they are used."""
    tree = ast.parse((REPO / path).read_text(encoding="utf-8"))
    local = [f"line {node.lineno}" for fn in ast.walk(tree)
             if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)) and fn.name != "__getattr__"
             for node in ast.walk(fn)
             if (isinstance(node, ast.ImportFrom) and (node.level > 0 or (node.module or "").startswith("optcal")))
             or (isinstance(node, ast.Import) and any(a.name.split(".")[0] == "optcal" for a in node.names))]
    assert not local, local
