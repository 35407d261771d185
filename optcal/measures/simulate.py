"""Simulated campaigns: the rows a robot with known errors would give each measurement type.

:func:`simulate_campaign` writes the block files and the campaign file of a list of block recipes
and returns the true nuisance values. Pivot and plane rows need joint values that put the true
tool point on the point or plane (within the noise): each row is an inverse-kinematics solve
(``scipy.optimize.least_squares`` from a random configuration near the point's own, so the
orientations vary), checked to round-off.

Recipes (``rows`` observations each)::

    {type: pivot, point: s0, rows: 12}                 # a point where a random pose puts the tool
    {type: distance, between: [s0, s1], sigma: 1e-3}   # the true distance
    {type: plane, plane: table, rows: 12}              # a plane through a random tool point
    {type: plane, known: true, rows: 8}                # the same, given as known
    {type: position | pose, rows: 20}
    {type: markers, markers: {m1: [0, 0, 50], m2: [30, 0, 40]}, rows: 20, missing: 0.2}
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import scipy.optimize
import yaml

from ..kinematics import kinematics_for
from ..kinematics.sampling import uniform_poses
from ..measurement_types.registry import measure_type


def _header(robot, extra):
    return ",".join([f"q{i}" for i in range(1, robot.n_joints + 1)] + list(extra))


def _write(path, robot, Q, cols=(), vals=None):
    f = np.array([robot.joint_factor(i) for i in range(robot.n_joints)])
    lines = [_header(robot, cols)]
    for k, q in enumerate(Q):
        cells = [repr(float(v)) for v in q * f]
        if vals is not None:
            cells += ["" if not np.isfinite(v) else repr(float(v)) for v in vals[k]]
        lines.append(",".join(cells))
    Path(path).write_text("\n".join(lines) + "\n", encoding="utf-8")


def _solve(pos, q_start, target_fun, tol):
    sol = scipy.optimize.least_squares(lambda q: target_fun(pos(q[None])[0]), q_start, xtol=1e-15,
                                       ftol=1e-15, gtol=1e-15, max_nfev=200)
    return sol.x if np.max(np.abs(target_fun(pos(sol.x[None])[0]))) <= tol else None


def _rows_on(pos, q_c, make_target, rows, rng, tol, spread=0.35):
    """``rows`` joint vectors, each solving ``make_target()`` (a fresh, possibly noisy, target per row)."""
    out = []
    for _ in range(50 * rows):
        if len(out) == rows:
            break
        q = _solve(pos, q_c + rng.normal(0.0, spread, len(q_c)), make_target(), tol)
        if q is not None:
            out.append(q)
    if len(out) < rows:
        raise RuntimeError("inverse kinematics failed for a simulated row")
    return np.array(out)


def simulate_campaign(layout, dp_true, recipes, folder, *, noise: float = 0.0, seed: int = 0,
                      name: str = "campaign.yaml"):
    """Write a simulated campaign (see the module docstring).

    Parameters
    ----------
    layout : ParameterLayout
    dp_true : array_like, shape ``(layout.n,)``
        True errors (internal units).
    recipes : list of dict
    folder : Path
    noise : float
        Gaussian noise per coordinate of position, pose and marker readings (length unit); a
        pivot row seats the tool point within ``noise`` per coordinate of its point, a plane row
        touches within ``noise`` of its plane.

    Returns
    -------
    path : Path
        The campaign file.
    truth : dict
        ``{nuisance name: true value}``.
    """
    folder = Path(folder)
    rng = np.random.default_rng(seed)
    robot = layout.robot
    kin = kinematics_for(layout)
    p_true = layout.expand(dp_true)
    pos = lambda Q: kin.positions(Q, p_true)  # noqa: E731
    L = robot.characteristic_length()
    tol = 1e-10 * L
    poses = uniform_poses(robot, 400, seed=seed, margin=0.1)
    truth, points, blocks = {}, {}, []
    for k, rec in enumerate(recipes):
        t = rec["type"]
        block = {key: v for key, v in rec.items() if key not in ("rows", "missing", "markers", "known")}
        file = f"block{k}_{t}.csv"
        n = int(rec.get("rows", 0))
        if t == "pivot":
            q_c = poses[rng.integers(len(poses))]
            c = pos(q_c[None])[0]
            points[rec["point"]] = c
            truth.update({f"point_{rec['point']}_{a}": float(v) for a, v in zip("xyz", c)})
            def seat(c=c):  # the hand seats the ball within `noise` of the socket centre
                ci = c + noise * rng.normal(size=3)
                return lambda p: p - ci

            _write(folder / file, robot, _rows_on(pos, q_c, seat, n, rng, tol))
            block["file"] = file
        elif t == "distance":
            a, b = rec["between"]
            block["length"] = float(np.linalg.norm(points[a] - points[b]))
            block.setdefault("sigma", 1e-4 * L)
        elif t == "plane":
            q_c = poses[rng.integers(len(poses))]
            nrm = rng.normal(size=3)
            nrm /= np.linalg.norm(nrm)
            d = float(nrm @ pos(q_c[None])[0])
            if d < 0:
                nrm, d = -nrm, -d
            def touch(nrm=nrm, d=d):  # a contact within `noise` of the plane
                di = d + noise * rng.normal()
                return lambda p: np.atleast_1d(nrm @ p - di)

            Q = _rows_on(pos, q_c, touch, n, rng, tol, spread=0.5)
            _write(folder / file, robot, Q)
            block["file"] = file
            if rec.get("known"):
                block["known"] = {"normal": nrm.tolist(), "offset": d}
            else:
                truth[f"plane_{rec['plane']}_normal"] = nrm.tolist()
                truth[f"plane_{rec['plane']}_offset"] = d
        elif t in ("position", "pose", "markers"):
            rotation = measure_type(t).has_rotation  # a pose: rotation vector columns, exact
            Q = poses[rng.choice(len(poses), n, replace=False)]
            T = kin.fk(Q, p_true)
            if t == "markers":
                ms = {m: np.asarray(v, dtype=float) for m, v in rec["markers"].items()}
                vals = np.hstack([np.einsum("mij,j->mi", T[:, :3, :3], v) + T[:, :3, 3] for v in ms.values()])
                for m, v in ms.items():
                    truth.update({f"marker_{m}_{a}": float(x) for a, x in zip("xyz", v)})
                cols = [f"{a}_{m}" for m in ms for a in "xyz"]
                block["markers"] = list(ms)
            else:
                vals, cols = T[:, :3, 3], ["x", "y", "z"]
                if rotation:
                    from scipy.spatial.transform import Rotation

                    vals = np.hstack([vals, Rotation.from_matrix(T[:, :3, :3]).as_rotvec()])
                    cols += ["rx", "ry", "rz"]
            noisy = 3 if rotation else vals.shape[1]
            vals = vals + noise * rng.normal(size=vals.shape) * (np.arange(vals.shape[1]) < noisy)
            miss = float(rec.get("missing", 0.0))
            if miss > 0:
                vals[rng.random(vals.shape) < miss] = np.nan
                block["missing"] = "allowed"
            _write(folder / file, robot, Q, cols, vals)
            block["file"] = file
        blocks.append(block)
    path = folder / name
    path.write_text(yaml.safe_dump({"blocks": blocks}, sort_keys=False), encoding="utf-8")
    return path, truth
