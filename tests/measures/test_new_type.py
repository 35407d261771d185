"""Adding a measurement type is its own module plus one registry line.

This module is that module: it defines a ``sphere`` type (the tool point on an unknown sphere of
known radius, e.g. a ball seat probed over its surface: ``r = ||p(q) - c|| - radius``, 1 row, ``c``
= ``point_<name>_x|y|z`` in the base frame), registers it with one line of
:data:`optcal.measurement_types.registry.TYPES` and runs noise-free campaigns with it (three spheres and a
known distance between two of their centres) through the machinery every type uses: reading and
checks, the generated-C residual and AD Jacobian, the closed-form start, the gauges (against an
independent numeric null space), the fit (reduced and constrained), ``optcal analyze`` and
``optcal identify``.
"""
from __future__ import annotations

import json

import casadi as ca
import numpy as np
import pytest
import yaml

from optcal.cli import main
from optcal.kinematics import kinematics_for
from optcal.kinematics.sampling import uniform_poses
from optcal.measurement_types import registry
from optcal.measurement_types.base import MeasureType, point_entity
from optcal.measures.campaign import load_campaign
from optcal.measures.consistency import aligned_error
from optcal.measures.fit import fit_campaign
from optcal.measures.gauges import campaign_gauges
from optcal.measures.problem import CampaignProblem
from optcal.measures.simulate import _write
from optcal.model.layout import ParameterLayout
from optcal.problem import Formulation

from ..conftest import ROBOTS


class SphereType(MeasureType):
    """``sphere``: the tool point on an unknown sphere of known ``radius`` (see the module docstring)."""

    name = "sphere"
    fields = ("joints", "point", "radius")
    required = ("file", "point", "radius")
    why_rows = " (three points do not locate a sphere)"

    def check(self, spec, at):
        return {**spec, "radius": at.number(spec["radius"], "radius", positive=True)}

    def rows(self, spec) -> int:
        return 1

    def min_rows(self, spec) -> int:
        return 4

    def entities(self, spec):
        return [point_entity(str(spec["point"]))]

    def residual(self, T, nu, y, spec):
        d = T[:3, 3] - nu[0:3]
        return ca.sqrt(ca.dot(d, d)) - y[0]

    def start_parts(self, entity, parts):
        """The algebraic sphere through the nominal tool points: ``|p|^2 = 2 c . p + k``, ``(3,)``."""
        P = np.concatenate([T0[:, :3, 3] for _, T0 in parts])
        sol = np.linalg.lstsq(np.hstack([2 * P, np.ones((len(P), 1))]), np.sum(P * P, axis=1), rcond=None)[0]
        return sol[:3]

    def read(self, table, spec, robot):
        Q = table.joints(robot, spec.get("joints"))
        radius = spec["radius"] * table.length_factor(robot, spec.get("unit"))
        return Q, np.full((len(Q), 1), radius), np.ones((len(Q), 1), dtype=bool)


@pytest.fixture(scope="module", autouse=True)
def sphere_registered():
    with pytest.MonkeyPatch.context() as mp:
        mp.setitem(registry.TYPES, "sphere", f"{__name__}:SphereType")  # the one line that adds the type
        yield
    registry._instances.pop("sphere", None)


SPHERES = {"b0": 30.0, "b1": 50.0, "b2": 40.0}


def onto_sphere(pos, Q, c, radius, h=1e-7):
    """Joint vectors ``Q`` ``(M, N)`` moved (minimum-norm Newton steps) until the tool point is on the
    sphere, to round-off."""
    for _ in range(30):
        r = np.linalg.norm(pos(Q) - c, axis=1) - radius
        if np.max(np.abs(r)) <= 1e-11 * radius:
            return Q
        g = np.stack([(np.linalg.norm(pos(Q + h * e) - c, axis=1) - radius - r) / h for e in np.eye(Q.shape[1])], 1)
        Q = Q - (r / np.sum(g * g, axis=1))[:, None] * g
    raise AssertionError("a simulated row did not reach its sphere")


def write_sphere_campaign(layout, dp, folder, rows=14, seed=5):
    """Noise-free sphere rows of the robot with errors ``dp``; ``(path, true centres)``."""
    robot, rng = layout.robot, np.random.default_rng(seed)
    pos = lambda Q: kinematics_for(layout).positions(Q, layout.expand(dp))  # noqa: E731
    poses = uniform_poses(robot, 50, seed=seed, margin=0.2)
    blocks, centres = [], {}
    for k, (name, radius) in enumerate(SPHERES.items()):
        q_c = poses[k]
        u = rng.normal(size=3)
        c = pos(q_c[None])[0] + radius * u / np.linalg.norm(u)  # q_c puts the tool on the sphere
        centres[name] = c
        Q = onto_sphere(pos, q_c + rng.normal(0.0, 0.35, (rows, len(q_c))), c, radius)
        _write(folder / f"{name}.csv", robot, Q)
        blocks.append({"type": "sphere", "file": f"{name}.csv", "point": name, "radius": radius})
    blocks.append({"type": "distance", "between": ["b0", "b1"], "sigma": 0.01,
                   "length": float(np.linalg.norm(centres["b0"] - centres["b1"]))})
    path = folder / "spheres.yaml"
    path.write_text(yaml.safe_dump({"blocks": blocks}, sort_keys=False))
    return path, centres


@pytest.fixture(scope="module")
def spheres(paper_robot, tmp_path_factory):
    """``(layout, dp, path, centres)``: true errors 0 on the entries the reduced formulation holds."""
    folder = tmp_path_factory.mktemp("spheres")
    layout = ParameterLayout.for_robot(paper_robot)
    dp = np.random.default_rng(3).normal(0, 1, layout.n) * np.where(layout.angle_mask, 1e-3, 0.5)
    for _ in range(3):
        path, centres = write_sphere_campaign(layout, dp, folder)
        held = layout.indices(CampaignProblem(layout, load_campaign(path, paper_robot)).gauges.redundant)
        if not np.any(dp[held]):
            return layout, dp, path, centres
        dp[held] = 0.0
    raise AssertionError("the held entries did not settle")


def test_a_sphere_campaign_reads_and_starts(spheres):
    layout, dp, path, centres = spheres
    problem = CampaignProblem(layout, load_campaign(path, layout.robot))
    assert [b.type.name for b in problem.campaign.blocks] == ["sphere"] * 3 + ["distance"]
    assert problem.nuisance_names == tuple(f"point_{n}_{a}" for n in SPHERES for a in "xyz")
    for name, c in centres.items():  # the algebraic start is near the true centre (nominal robot)
        start = problem.z_start[problem.entity_columns[("point", name)]]
        assert np.linalg.norm(start - c) < 0.2 * SPHERES[name], name
    assert problem.n_data == 3 * 14 + 1


def test_the_sphere_gauges_span_the_numeric_null_space(spheres):
    layout, dp, path, centres = spheres
    problem = CampaignProblem(layout, load_campaign(path, layout.robot))
    z = np.concatenate([dp, *centres.values()])
    r, J = problem.full_residual_and_jacobian(z)
    assert np.max(np.abs(r)) < 1e-8
    Js = J * problem.full_column_scales
    sv = np.linalg.svd(Js, compute_uv=False)
    null_dim = int(np.sum(sv <= 1e-9 * sv[0])) + (Js.shape[1] - len(sv))
    g = campaign_gauges(problem, z)
    G = g.vectors / problem.full_column_scales[:, None]
    assert np.linalg.matrix_rank(G, tol=1e-8 * np.abs(G).max()) == null_dim == G.shape[1] > 0, (null_dim, g.words,
                                                                                            g.robot_redundancies)
    assert np.linalg.norm(Js @ G) <= 1e-7 * sv[0] * np.linalg.norm(G)
    words = g.words
    assert any(w.startswith("joint 1 offset: a base rotation about z (absorbed by the unknown points)") for w in words)
    assert not any(w.startswith("length scale") for w in words), words  # the radii carry a length


def held_out_error(layout, dp_true, dp_fit):
    kin = kinematics_for(layout)
    Q = uniform_poses(layout.robot, 40, seed=11, margin=0.1)
    return float(np.max(aligned_error(*(kin.positions(Q, layout.expand(v)) for v in (dp_fit, dp_true)))))


@pytest.mark.parametrize("kind", ["reduced", "constrained"])
def test_a_sphere_fit_recovers_the_truth(spheres, kind):
    layout, dp, path, centres = spheres
    problem = CampaignProblem(layout, load_campaign(path, layout.robot), Formulation(kind))
    res = fit_campaign(problem, "levenberg-marquardt", {"max_iter": 200})
    assert res.converged, res.message
    assert held_out_error(layout, dp, np.zeros(layout.n)) > 0.5
    assert held_out_error(layout, dp, res.z[: layout.n]) <= 1e-8 * layout.robot.characteristic_length()
    assert [b["type"] for b in res.blocks] == ["sphere"] * 3 + ["distance"]
    assert all(b["max"] <= 1e-8 for b in res.blocks), res.blocks
    assert set(res.std) >= {"point_b0_x", "point_b2_z"}


def test_analyze_and_identify_take_a_sphere_campaign(spheres, tmp_path, capsys):
    layout, dp, path, centres = spheres
    robot = str(ROBOTS / "zhang2022_6r.yaml")
    assert main(["analyze", robot, str(path), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["nuisance_names"][:3] == ["point_b0_x", "point_b0_y", "point_b0_z"] and doc["gauges"]
    out = tmp_path / "cal.yaml"
    assert main(["identify", robot, str(path), "-o", str(out), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["status"] == "converged" and out.is_file() and doc["blocks"][0]["type"] == "sphere"
    assert doc["blocks"][0]["rms"] < 1e-8


def test_a_bad_sphere_field_is_one_line(spheres, tmp_path, capsys):
    layout, dp, path, centres = spheres
    doc = yaml.safe_load(path.read_text())
    doc["blocks"][1]["radius"] = -2
    doc["blocks"] = [{**b, "file": str(path.parent / b["file"])} if "file" in b else b for b in doc["blocks"]]
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(doc))
    assert main(["analyze", str(ROBOTS / "zhang2022_6r.yaml"), str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "block 2 (sphere), field 'radius': expected a finite number > 0, got -2" in err
