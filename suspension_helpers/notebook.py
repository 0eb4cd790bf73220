"""What every notebook of the study starts with, in one line::

    from suspension_helpers.notebook import *; started = setup()

The names the notebooks use: numpy and pandas (``np``, ``pd``), the package (``sh``) and its
modules (none named as a notebook parameter is: ``comfort`` is one, so its ``comfort_band`` comes
alone), the two calls every notebook makes at its ends (``notebook_inputs``, the check of its
parameters; ``save_figure`` and ``write_results``), and :func:`setup`, which sets the study's
plotting style and table formatter once (``plotting.use_style``) and returns the time the
notebook started (its run time in results.json).
"""
import time

import numpy as np
import pandas as pd

import suspension_helpers as sh

from . import (actuator_flows, actuators, claims, design_space_flows, explorer, flows, lqr_bound, metrics,
               objectives, parameters, pareto, plotting, random_roads, report, ride_response, robustness_flows)
from .comfort import comfort_band
from .inputs import check_parameters, notebook_inputs
from .notebook_outputs import save_figure, write_results

__all__ = ["np", "pd", "sh", "actuator_flows", "actuators", "claims", "comfort_band", "design_space_flows",
           "explorer", "flows", "lqr_bound", "metrics", "objectives", "parameters", "pareto", "plotting",
           "random_roads", "report", "ride_response", "robustness_flows", "check_parameters", "notebook_inputs",
           "save_figure", "write_results", "setup", "time"]


def setup() -> float:
    """The study's style for figures and tables, once a notebook; returns ``time.perf_counter()``."""
    plotting.use_style()
    return time.perf_counter()
