"""The one converter between typed results and results.json data (optcal.results.codec)."""
from __future__ import annotations

import importlib
import json
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np
import pytest

from optcal.results.codec import Codec, JsonResult, json_field, omit_none
from optcal.solvers.status import Status


@dataclass(frozen=True)
class Inner(JsonResult):
    a: float
    note: str | None = json_field(default=None, omit=omit_none("note"))


@dataclass(frozen=True, eq=False)
class Outer(JsonResult):
    name: str
    lam: float | None = json_field("lambda")
    vector: np.ndarray = json_field("data.vector")
    count: int = json_field("data.n")
    extra: MappingProxyType = json_field("data.*")
    inner: Inner | None
    inners: tuple[Inner, ...]
    by_name: MappingProxyType[str, Inner]
    status: MappingProxyType[Status, int]
    loose: object
    tags: tuple = json_field(missing=("old",))
    doubled: int = json_field(codec=Codec(dump=lambda v: 2 * v, load=lambda d: d // 2))
    kind: str = json_field(default="outer", init=False)


def _outer(**changes):
    fields = dict(name="x", lam=None, vector=np.array([[1.0, 2.0], [3.0, 4.5]]), count=2,
                  extra=MappingProxyType({"seed": 7}), inner=Inner(1.5), inners=(Inner(2.0, "n"),),
                  by_name=MappingProxyType({"p": Inner(3.0)}), status=MappingProxyType({Status.CONVERGED: 3}),
                  loose={"k": [1, {"z": 2}]}, tags=("t",), doubled=21)
    return Outer(**{**fields, **changes})


def test_fields_write_the_document_their_metadata_names():
    doc = _outer().to_json()
    assert doc == {"name": "x", "lambda": None, "data": {"vector": [[1.0, 2.0], [3.0, 4.5]], "n": 2, "seed": 7},
                   "inner": {"a": 1.5}, "inners": [{"a": 2.0, "note": "n"}], "by_name": {"p": {"a": 3.0}},
                   "status": {"converged": 3}, "loose": {"k": [1, {"z": 2}]}, "tags": ["t"], "doubled": 42,
                   "kind": "outer"}
    json.dumps(doc, allow_nan=False)  # plain JSON data


def test_a_document_reads_back_to_typed_values_and_writes_again_key_for_key():
    doc = json.loads(json.dumps(_outer().to_json()))
    back = Outer.from_json(doc)
    assert back.to_json() == doc
    assert isinstance(back.vector, np.ndarray) and back.vector.shape == (2, 2) and back.vector[1, 1] == 4.5
    assert back.extra == {"seed": 7} and isinstance(back.extra, MappingProxyType)
    assert back.inner == Inner(1.5) and back.inners == (Inner(2.0, "n"),) and back.by_name["p"] == Inner(3.0)
    assert dict(back.status) == {Status.CONVERGED: 3}
    assert back.loose["k"] == (1, MappingProxyType({"z": 2})) and back.doubled == 21 and back.kind == "outer"


def test_absent_keys_read_as_their_missing_value_default_or_none():
    doc = _outer().to_json()
    del doc["tags"], doc["inner"]
    back = Outer.from_json(doc)
    assert back.tags == ("old",) and back.inner is None and back.inners[0].note == "n"


def test_non_finite_numbers_are_written_as_null():
    assert _outer(lam=float("nan")).to_json()["lambda"] is None
    assert _outer(vector=np.array([np.inf]), count=1).to_json()["data"]["vector"] == [None]


@pytest.mark.parametrize("kind", ["simulation", "real_data", "pose_selection", "campaign"])
def test_every_result_class_reads_and_writes_through_the_converter(kind):
    module = importlib.import_module(f"optcal.results.{kind}")
    classes = [v for v in vars(module).values() if isinstance(v, type) and v.__module__ == module.__name__
               and issubclass(v, JsonResult)]
    assert classes and all("to_json" not in vars(c) for c in classes)


def test_a_campaign_document_reads_back_and_writes_again_key_for_key():
    from optcal.results.campaign import CampaignResults

    doc = {"kind": "campaign", "name": "c", "robot": "iiwa", "length_unit": "m",
           "fits": [{"label": "front", "gauges": ["tool frame"], "prior": {}, "test_consistency": 0.1}],
           "designs": [{"label": "d", "blocks": ["position"], "max_error": [0.1, 0.2]}],
           "published": {"value": 0.3}}
    r = CampaignResults.from_json(json.loads(json.dumps(doc)))
    assert r.fits[0]["gauges"] == ("tool frame",) and r.published["value"] == 0.3 and r.kind == "campaign"
    assert r.to_json() == doc
    assert CampaignResults.from_json({k: v for k, v in doc.items() if k != "published"}).published is None
