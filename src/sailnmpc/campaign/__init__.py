"""Robustness campaigns: a scenario over wind seeds, variations, rotations and plant/model
mismatch, run on a local process pool or a Dask cluster, aggregated into distributions.

>>> from sailnmpc.campaign import build_campaign, run_campaign
>>> spec = build_campaign("paper-comb", seeds=4, rotate="0:360:90")  # doctest: +SKIP
>>> agg = run_campaign(spec, "out/comb-rot")  # doctest: +SKIP
>>> agg["distributions"]["legs.2.D_mean_m"]["p95"]  # doctest: +SKIP
"""

from sailnmpc.campaign.runner import run_campaign
from sailnmpc.campaign.runs import expand
from sailnmpc.campaign.spec import CampaignError, CampaignSpec, RunSpec, Variation, build_campaign

__all__ = [
    "CampaignError",
    "CampaignSpec",
    "RunSpec",
    "Variation",
    "build_campaign",
    "expand",
    "run_campaign",
]
