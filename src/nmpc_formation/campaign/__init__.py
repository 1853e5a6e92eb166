"""Monte Carlo campaigns: a base scenario and axes (seeds, noise, radio loss, R_c, team size, initial
perturbations, modes) expanded into runs, flown on Dask distributed, stored as Parquet, summarised.

Layer: imports the core only (and dask, pyarrow); ``cli.campaign`` is its command line.
"""

from .execute import Outcome, run_campaign
from .flight import TIMING_COLUMNS, fly
from .spec import Campaign, CampaignError, Run, load_campaign, parse_campaign
from .store import ResultStore
from .summary import markdown, plot, summarise

__all__ = ["Campaign", "CampaignError", "Run", "load_campaign", "parse_campaign", "fly", "TIMING_COLUMNS",
           "ResultStore", "run_campaign", "Outcome", "summarise", "markdown", "plot"]
