"""Redundancy analysis: numeric identifiability (:mod:`.numeric`; the choice of kept parameters
:mod:`.basis`), the paper's analytic rules (:mod:`.rules`; applied to a layout :mod:`.analytic`),
model completeness (:mod:`.completeness`) and the combined report (:mod:`.redundancy`)."""
from .analytic import AnalyticResult, analytic_redundancy
from .basis import preference_order
from .completeness import Completeness, completeness
from .numeric import DEFAULT_RTOL, Identifiability, identifiability
from .redundancy import RedundancyReport, analyze
from .rules import RULES

__all__ = ["DEFAULT_RTOL", "RULES", "AnalyticResult", "Completeness", "Identifiability",
           "RedundancyReport", "analytic_redundancy", "analyze", "completeness", "identifiability",
           "preference_order"]
