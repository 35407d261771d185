"""Problem files of ``kind: campaign`` studies (:mod:`optcal.study.campaign_kind`).

Real data: each fit calibrates on the ``train`` campaign and judges the calibrated robot on the
``test`` campaigns by their pivot consistency (:mod:`optcal.measures.consistency`)::

    kind: campaign
    name: mukca-panda
    robot: data/real/mukca_pivot/panda.urdf
    chain: panda_link0:ball_link
    tool: true                  # base: false; params: all (--params tokens)
    fits:
      - {label: front, train: data/.../panda_1_front.yaml, test: [data/.../panda_1_right.yaml]}
      - {label: front + prior, train: ..., test: [...], params: "all,scale",
         prior: {length: 0.0013, angle: 0.0013, scale: 0.001}}
    published: {value: 0.000347, what: "MUKCa README: Panda test pivot consistency"}

A fit's ``params`` overrides the study's (joint terms such as ``scale`` allowed: the robot gets
them, :func:`optcal.model.joint_terms.with_joint_terms`); ``prior`` puts a zero-mean prior of
those tolerances (robot length unit, radians, dimensionless) on the robot's errors
(:mod:`optcal.measures.prior`; frames and nuisance free); ``candidate: {params, alpha}`` fits that
model too and keeps it when the training data select it (:mod:`optcal.study.campaign_select`:
its nested F test at level ``alpha``, default 0.01, and its workspace risk).

Simulation: ``trials`` campaigns per design, simulated (:mod:`optcal.measures.simulate`) for a
robot with random true errors (``true_errors``: standard deviations, robot length unit and
radians), fitted and judged on ``validation_poses`` new poses by the largest distance of the
calibrated tool points to the true ones after the best rigid (and, with a length-scale gauge,
similarity) motion, i.e. up to what no design can see::

    kind: campaign
    robot: ../yaml_robots/zhang2022_6r.yaml
    trials: 4
    true_errors: {length: 0.5, angle: 0.001}
    designs:
      - {label: one plane, blocks: [{type: plane, plane: a, rows: 30}]}
      - {label: three planes, blocks: [{type: plane, plane: a, rows: 10}, ...]}
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from ..checks import Checks
from ..errors import ProblemError
from ..measurement_types.registry import TYPES
from .campaign_select import ALPHA

KIND = "problem file"
KEYS = ("kind", "name", "description", "robot", "chain", "base", "tool", "params", "iterations", "fits",
        "published", "trials", "seed", "true_errors", "noise", "validation_poses", "designs")


@dataclass(frozen=True)
class CampaignStudySpec:
    name: str
    description: str
    robot_path: Path
    chain: str | None
    base: bool
    tool: bool
    params: str
    iterations: int
    fits: tuple = ()          # ({label, train: Path, test: (Path, ...)}, ...)
    published: dict | None = None
    trials: int = 0
    seed: int = 0
    true_errors: dict = field(default_factory=dict)
    noise: float = 0.0
    validation_poses: int = 50
    designs: tuple = ()       # ({label, blocks: [recipe, ...]}, ...)

    @property
    def inputs(self) -> list:
        out = [self.robot_path]
        for f in self.fits:
            out += [f["train"], *f["test"]]
        return out


def _candidate(c, cand, where) -> dict | None:
    """A fit's ``candidate: {params, alpha}`` (:mod:`optcal.study.campaign_select`), or None."""
    if cand is None:
        return None
    cand = c.mapping(cand, where, ("params", "alpha"), ("params",))
    return {"params": c.string(cand["params"], f"{where}.params"),
            "alpha": c.number(cand.get("alpha", ALPHA), f"{where}.alpha", lo=0.0, lo_open=True, hi=1.0)}


def parse_campaign_study(doc, path) -> CampaignStudySpec:
    """Check a ``kind: campaign`` problem file (ProblemError, one line naming the field)."""
    c = Checks(KIND, path, ProblemError)
    doc = c.mapping(doc, None, KEYS, ("robot",))
    name = c.string(doc.get("name", Path(path).stem), "name")
    fits, designs = [], []
    for i, f in enumerate(c.items(doc["fits"], "fits", maximum=100) if "fits" in doc else []):
        f = c.mapping(f, f"fits[{i}]", ("label", "train", "test", "params", "prior", "candidate"),
                      ("label", "train", "test"))
        test = c.items(f["test"], f"fits[{i}].test", maximum=100)
        prior = c.mapping(f.get("prior", {}), f"fits[{i}].prior", ("length", "angle", "scale"), ())
        fits.append({"label": c.string(f["label"], f"fits[{i}].label"),
                     "train": c.file(f["train"], f"fits[{i}].train"),
                     "test": tuple(c.file(t, f"fits[{i}].test[{k}]") for k, t in enumerate(test)),
                     "params": c.string(f["params"], f"fits[{i}].params") if "params" in f else None,
                     "prior": {k: c.number(v, f"fits[{i}].prior.{k}", lo=1e-12) for k, v in prior.items()},
                     "candidate": _candidate(c, f.get("candidate"), f"fits[{i}].candidate")})
    for i, d in enumerate(c.items(doc["designs"], "designs", maximum=100) if "designs" in doc else []):
        d = c.mapping(d, f"designs[{i}]", ("label", "blocks"), ("label", "blocks"))
        blocks = c.items(d["blocks"], f"designs[{i}].blocks", maximum=100)
        for k, b in enumerate(blocks):
            b = c.mapping(b, f"designs[{i}].blocks[{k}]", ("type", "point", "plane", "rows", "between", "known",
                                                            "markers", "missing", "sigma"), ("type",))
            c.choice(b["type"], f"designs[{i}].blocks[{k}].type", tuple(TYPES))
            if b["type"] != "distance":
                c.integer(b.get("rows"), f"designs[{i}].blocks[{k}].rows", lo=1, hi=10000)
        designs.append({"label": c.string(d["label"], f"designs[{i}].label"), "blocks": list(blocks)})
    if not fits and not designs:
        c.fail("fits", "a campaign study needs 'fits' (real data) or 'designs' (simulation)")
    te = c.mapping(doc.get("true_errors", {"length": 0.5, "angle": 0.001}), "true_errors", ("length", "angle"),
                   ("length", "angle"))
    return CampaignStudySpec(
        name=name, description=str(doc.get("description", "")), robot_path=c.file(doc["robot"], "robot"),
        chain=c.string(doc["chain"], "chain") if "chain" in doc else None,
        base=c.boolean(doc.get("base", False), "base"), tool=c.boolean(doc.get("tool", False), "tool"),
        params=c.string(doc.get("params", "all"), "params"),
        iterations=c.integer(doc.get("iterations", 100), "iterations", lo=1, hi=10000),
        fits=tuple(fits), published=doc.get("published"),
        trials=c.integer(doc.get("trials", 3), "trials", lo=1, hi=1000) if designs else 0,
        seed=c.integer(doc.get("seed", 0), "seed", lo=0, hi=2 ** 31),
        true_errors={"length": c.number(te["length"], "true_errors.length", lo=0.0),
                     "angle": c.number(te["angle"], "true_errors.angle", lo=0.0)},
        noise=c.number(doc.get("noise", 0.0), "noise", lo=0.0),
        validation_poses=c.integer(doc.get("validation_poses", 50), "validation_poses", lo=3, hi=100000),
        designs=tuple(designs))
