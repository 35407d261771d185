"""Names of :mod:`optcal.measures` for editors and type checkers; the same imports run lazily at
run time (:func:`optcal.lazy.stub_exports` reads this file)."""
from ..measurement_types.registry import measure_type as measure_type, TYPES as TYPES
from .campaign import Campaign as Campaign, load_campaign as load_campaign
from .campaign_path import is_campaign_path as is_campaign_path
from .fit import CampaignResult as CampaignResult, fit_campaign as fit_campaign
from .gauges import campaign_gauges as campaign_gauges, Gauge as Gauge
from .problem import CampaignProblem as CampaignProblem
