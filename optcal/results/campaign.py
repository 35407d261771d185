"""Typed results of a ``kind: campaign`` study (:mod:`optcal.study.campaign_kind`):
:class:`CampaignResults`, written by the study and read by its report
(:mod:`optcal.report.campaign_study`). Lengths in the robot's unit. JSON through the results'
codec (:mod:`optcal.results.codec`)."""
from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType

from .codec import JsonResult, json_field


@dataclass(frozen=True)
class CampaignResults(JsonResult):
    """The ``results.json`` of a campaign study (lengths in the robot's unit).

    Attributes
    ----------
    name, robot, length_unit : str
    fits : sequence of mapping
        One per real-data fit (:func:`optcal.study.campaign_kind.run_campaign_study`), in file order.
    designs : sequence of mapping
        One per simulated design, in file order.
    published : mapping or None
        The published figure the study compares with.
    """

    name: str
    robot: str
    length_unit: str
    fits: tuple
    designs: tuple
    published: MappingProxyType | None = json_field(missing=None)
    kind: str = json_field(default="campaign", init=False)
