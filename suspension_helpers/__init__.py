"""Helpers for the quarter- and full-car suspension study (Mudduluru & Chizari).

One package, imported by every notebook: ``parameters`` (Table 2), ``models`` (state space,
eq. 2.1-2.12, PID closed loop), ``roads`` (eq. 2.14-2.15, double bump), ``simulation`` (exact,
batched), ``metrics``, ``ga`` (MATLAB ``ga`` semantics), ``objectives`` (GA-LQR, GA-CB),
``plotting`` (one style for every figure) and ``study`` (the papermill runner).
"""
from . import frequency
from .models import full_car, quarter_car
from .parameters import FullCarParameters, QuarterCarParameters
from .roads import RoadSettings, cosine_bump, full_car_road, quarter_car_road, rectangular_cleat
from .simulation import UnstableDesignError, simulate, simulate_frame, simulate_peaks

__version__ = "0.1.0"

__all__ = [
    "FullCarParameters", "QuarterCarParameters", "full_car", "quarter_car", "RoadSettings",
    "cosine_bump", "rectangular_cleat", "quarter_car_road", "full_car_road", "simulate",
    "simulate_frame", "simulate_peaks", "UnstableDesignError",
]
