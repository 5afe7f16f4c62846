"""Campaigns: Monte Carlo and sweeps from a TOML file, in-process or on Dask, Parquet, resume."""

from adaptflight.campaigns.config import CampaignConfig, load_campaign
from adaptflight.campaigns.runner import CampaignResult, load_results, run_campaign, run_shard

__all__ = [
    "CampaignConfig",
    "CampaignResult",
    "load_campaign",
    "load_results",
    "run_campaign",
    "run_shard",
]
