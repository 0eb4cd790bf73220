"""An explorer of the quarter car: move Ks, Cs, Kp, Ki, Kd and the road, see the response.

The road is the paper's double bump (its height, length and speed on sliders) or an ISO 8608
class (``road``, at the same speed): then 20 s of a profile of that class (seed 1), and the
car's exact stationary a_w on it (``ride_response.stationary_response``) beside the record's.

* :class:`QuarterCarExplorer`: one figure (Wk-weighted body acceleration, travel, tyre
  deflection, actuator force) and a metrics table, recomputed and rendered to a PNG by
  :meth:`update` for any values; the sliders of :func:`explorer_widget` call it and show the
  PNG (ipywidgets, in JupyterLab).
* :func:`small_multiples`: the static counterpart for a headless run and the HTML report: one
  row per variable, the response at the low end, the middle and the high end of its slider
  with the others at the Table 2 / Table 3 values.

Each update builds the model of one design, simulates it with the study's engine (exact
discretisation, the road's first-order hold) and draws the new lines on a kept image of the
axes (drawing the axes' text is what takes the time); ``make bench`` measures an update.
"""
from __future__ import annotations

import io
import time

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from .comfort import comfort_band
from .models import quarter_car, with_weighting
from .objectives import LIMITS
from .parameters import QuarterCarParameters, published_designs
from .random_roads import ISO_CLASSES, RandomRoadSettings, quarter_car_random_road
from .ride_response import stationary_response
from .roads import RoadSettings, quarter_car_road
from .simulation import simulate

# slider: (low, high, step, unit); the design variables' ranges are Table 1's bounds, the gains
# from 0 (passive) up; the road's a band around the paper's bump
SLIDERS = {
    "ks": (15000.0, 80000.0, 500.0, "N/m"),
    "cs": (400.0, 5500.0, 50.0, "N s/m"),
    "kp": (0.0, 150000.0, 1000.0, "N/m"),
    "ki": (0.0, 150000.0, 1000.0, "N/(m s)"),
    "kd": (0.0, 150000.0, 1000.0, "N s/m"),
    "road_height": (0.01, 0.20, 0.01, "m"),
    "road_length": (1.0, 10.0, 0.5, "m"),
    "road_speed": (0.5, 20.0, 0.5, "m/s"),
}
ROADS = ("bump", *ISO_CLASSES)       # the road chooser: the paper's bump or an ISO 8608 class
RANDOM_ROAD_SECONDS = 20.0          # s of a random road in one update
SIGNALS = (("zs_acc_Wk", "body acceleration, Wk-weighted [m/s²]"),
           ("travel_qc", "suspension travel [m]"),
           ("tyre_deflection_qc", "tyre deflection [m]"),
           ("force_qc", "actuator force [N]"))


def start_values(params: QuarterCarParameters | None = None) -> dict:
    """Table 2's springs and damper, Table 3's GA-LQR gains, the paper's bump (notebook 01)."""
    params = params or QuarterCarParameters.from_table()
    gains = published_designs()["quarter_car"]["ga_lqr"]
    road = RoadSettings()
    return {"ks": params.ks, "cs": params.cs, **{g: float(gains[g]) for g in ("kp", "ki", "kd")},
            "road_height": road.height, "road_length": road.length, "road_speed": road.speed,
            "road": "bump"}


def check_values(values: dict) -> dict:
    """Every value a number within its slider's range, ``road`` one of :data:`ROADS` (the
    error names the value and what it may be)."""
    unknown = sorted(set(values) - set(SLIDERS) - {"road"})
    if unknown:
        raise ValueError(f"unknown explorer value(s) {unknown}; known: {[*SLIDERS, 'road']}")
    if "road" in values and (not isinstance(values["road"], str) or values["road"] not in ROADS):
        raise ValueError(f"road must be one of {ROADS} (the bump, or an ISO 8608 class); got {values['road']!r}")
    for name, value in values.items():
        if name == "road":
            continue
        low, high, _, unit = SLIDERS[name]
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) \
                or not low <= value <= high:
            raise ValueError(f"{name} must be a number in [{low:g}, {high:g}] {unit}; got {value!r}")
    return values


def check_start(start: dict) -> dict:
    """The entries of the notebook parameter ``start`` (:func:`check_values`), the error naming
    the parameter; the declaration's check of its entries, so the runner makes it before any
    kernel starts."""
    try:
        return check_values(start)
    except ValueError as exc:
        raise ValueError(f"parameter 'start' has a bad entry: {exc}") from None


def random_road(road_class: str, speed: float, seconds: float = RANDOM_ROAD_SECONDS, seed: int = 1):
    """``seconds`` of an ISO 8608 profile of ``road_class`` at ``speed``: one period of a
    profile of that length, wavelengths from the length itself down to 0.1 m, a fade-in over
    the first quarter (at most 10 m), at least 5 samples per 0.1 m."""
    length = seconds * speed
    settings = RandomRoadSettings(road_class=road_class, speed=speed, length=length, seed=seed,
                                  band=(1.001 / length, 10.0), lead_in=min(10.0, length / 4),
                                  dt=min(0.002, 0.02 / speed))
    return quarter_car_random_road(settings)


def response(values: dict, params: QuarterCarParameters | None = None):
    """(t, signals {name: (T,)}, metrics {label: value}) of one quarter-car design on the
    double bump of the given height, length and speed (the study's 10 s horizon, as in every
    notebook, so the same design has the same a_w here and in notebooks 02 and 07; the road's
    end plus 5 s when the road lasts longer), or on :func:`random_road` (``road`` an ISO 8608
    class): there a_w is the exact stationary value, and the record's own beside it (after
    the fade-in)."""
    values = check_values(values)
    params = params or QuarterCarParameters.from_table()
    road_class = values.get("road", "bump")
    if road_class == "bump":
        settings = RoadSettings(height=values["road_height"], length=values["road_length"],
                                speed=values["road_speed"])
        end = settings.road_length / settings.speed
        if end + 1.0 > settings.horizon:               # a slow bump: 5 s beyond the road's end
            settings = settings.replace(horizon=float(np.ceil(end)) + 5.0)
        road = quarter_car_road(settings)
    else:
        road = random_road(road_class, values["road_speed"])
    system = with_weighting(quarter_car(params, ks=values["ks"], cs=values["cs"], kp=values["kp"],
                                        ki=values["ki"], kd=values["kd"]), "zs_acc", "Wk")
    result = simulate(system, road, outputs=["zs_acc"] + [name for name, _ in SIGNALS])
    if not result.stable[0]:
        return road.t, None, {"stable": False}
    signals = {name: result[name][0] for name in result.names}
    a_w = float(np.sqrt(np.mean(signals["zs_acc_Wk"] ** 2)))
    extra = {}
    if road_class != "bump":
        after_fade = road.t >= road.settings.lead_in / road.settings.speed
        extra = {"a_w of this record [m/s²]": float(np.sqrt(np.mean(signals["zs_acc_Wk"][after_fade] ** 2)))}
        response = stationary_response(system, road_class, values["road_speed"])
        a_w = float(response.a_w[0])
        # travel beyond the bump stops or the tyre off the ground: numbers of no real car
        extra["within the linear model"] = bool(response.within_model[0])
    metrics = {
        "a_w [m/s²]": a_w, **extra, "ISO 2631-1 (public transport)": comfort_band(a_w),
        "peak body acceleration [m/s²]": float(np.abs(signals["zs_acc"]).max()),
        "peak travel [m]": float(np.abs(signals["travel_qc"]).max()),
        "peak tyre deflection [m]": float(np.abs(signals["tyre_deflection_qc"]).max()),
        "peak actuator force [N]": float(np.abs(signals["force_qc"]).max()),
        "stable": True,
    }
    return road.t, signals, metrics


class QuarterCarExplorer:
    """A figure of the response and the latest metrics; :meth:`update` recomputes both.

    Drawing the axes (their tick labels, mostly) costs several times the simulation, so the
    figure keeps an image of its axes (:attr:`background`) and an update draws only the four
    lines and the title on a copy of it. The axes are redrawn when a line leaves its y-range
    or shrinks below 40 % of it, or when the duration of the run changes."""

    def __init__(self, params=None, values=None, dpi=72):
        self.params = params or QuarterCarParameters.from_table()
        self.values = {**start_values(self.params), **(values or {})}
        # not pyplot's (never shown inline), no layout engine: the study's style turns on
        # constrained layout, which would be redone at every draw
        self.figure = Figure(figsize=(9, 5), dpi=dpi, layout="none")
        self.canvas = FigureCanvasAgg(self.figure)
        self.axes = self.figure.subplots(2, 2, sharex=True).ravel()
        self.lines = {}
        for ax, (name, label) in zip(self.axes, SIGNALS):
            self.lines[name], = ax.plot([], [], color="C1", animated=True)
            ax.set_title(label, fontsize=9)
            ax.xaxis.set_major_locator(MaxNLocator(4))
            ax.yaxis.set_major_locator(MaxNLocator(4))
        for ax in self.axes[2:]:
            ax.set_xlabel("time [s]")
        self.axes[1].axhline(LIMITS["travel"], color="0.6", linestyle=":", linewidth=0.8)
        self.axes[2].axhline(LIMITS["tyre"], color="0.6", linestyle=":", linewidth=0.8)
        self.title = self.figure.suptitle("", fontsize=10, animated=True)
        self.figure.subplots_adjust(left=0.08, right=0.98, bottom=0.1, top=0.86, hspace=0.3,
                                    wspace=0.22)
        self.background = None
        self.metrics = {}
        self.png = b""
        self.update()

    def update(self, **changes) -> float:
        """Apply ``changes`` (slider values), recompute, render the figure to :attr:`png`; the
        seconds it took."""
        started = time.perf_counter()
        values = check_values({**self.values, **changes})
        t, signals, self.metrics = response(values, self.params)
        self.values = values
        redraw = self.background is None
        for ax, (name, _) in zip(self.axes, SIGNALS):
            y = signals[name] if signals is not None else np.full_like(t, np.nan)
            self.lines[name].set_data(t, y)
            finite = y[np.isfinite(y)]
            span = float(np.abs(finite).max()) if finite.size else 1.0
            limit = ax.get_ylim()[1]
            if redraw or not 0.4 * limit <= span <= limit or ax.get_xlim()[1] != t[-1]:
                ax.set_ylim(-1.1 * span - 1e-9, 1.1 * span + 1e-9)
                ax.set_xlim(0.0, t[-1])
                redraw = True
        where = ("the bump" if values["road"] == "bump"
                 else f"ISO 8608 class {values['road']} at {values['road_speed']:g} m/s, exact")
        self.title.set_text("unstable: the closed loop fails the stability rule" if signals is None
                            else f"a_w {self.metrics['a_w [m/s²]']:.3f} m/s² "
                                 f"({self.metrics['ISO 2631-1 (public transport)']}; {where})")
        self.png = self._render(redraw)
        return time.perf_counter() - started

    def _render(self, redraw: bool) -> bytes:
        """The figure as PNG bytes: the axes from :attr:`background` (drawn again if
        ``redraw``), the animated lines and title drawn on it."""
        from PIL import Image

        if redraw:
            self.canvas.draw()                   # animated artists are left out
            self.background = self.canvas.copy_from_bbox(self.figure.bbox)
        else:
            self.canvas.restore_region(self.background)
        for ax, line in zip(self.axes, self.lines.values()):
            ax.draw_artist(line)
        self.figure.draw_artist(self.title)
        buffer = io.BytesIO()
        Image.frombuffer("RGBA", self.canvas.get_width_height(), self.canvas.buffer_rgba()).save(
            buffer, format="png", compress_level=1)
        return buffer.getvalue()


def explorer_widget(explorer: QuarterCarExplorer | None = None):
    """Sliders for every value of :data:`SLIDERS` and a chooser of the road (:data:`ROADS`)
    beside the explorer's figure and metrics, each move redrawing both (ipywidgets; shown
    live in JupyterLab)."""
    import ipywidgets as widgets
    explorer = explorer or QuarterCarExplorer()
    image = widgets.Image(value=explorer.png, format="png")
    table = widgets.HTML()

    def show_metrics():
        table.value = pd.Series(explorer.metrics, name="this design").to_frame().to_html()

    sliders = {}
    for name, (low, high, step, unit) in SLIDERS.items():
        sliders[name] = widgets.FloatSlider(value=explorer.values[name], min=low, max=high,
                                            step=step, description=f"{name} [{unit}]",
                                            continuous_update=False,
                                            style={"description_width": "initial"})
    sliders["road"] = widgets.Dropdown(options=ROADS, value=explorer.values["road"],
                                       description="road (bump or ISO 8608 class)",
                                       style={"description_width": "initial"})

    def moved(change):
        explorer.update(**{name: s.value for name, s in sliders.items()})
        image.value = explorer.png
        show_metrics()

    for slider in sliders.values():
        slider.observe(moved, names="value")
    show_metrics()
    return widgets.HBox([widgets.VBox(list(sliders.values())), widgets.VBox([image, table])])


VARIABLES = ("ks", "cs", "kp", "ki", "kd")


def _panel(params, values, points):
    """(variable, value, t, signals, metrics) for each variable at ``points`` values across its
    slider, the others at ``values``."""
    for name in VARIABLES:
        low, high, _, _ = SLIDERS[name]
        for value in np.linspace(low, high, points):
            yield (name, float(value), *response({**values, name: float(value)}, params))


def variable_sweep(params=None, values=None, points=3):
    """The metrics of :func:`response` for each variable across its slider (``points`` values,
    the others at ``values``, default :func:`start_values`), one row each."""
    params = params or QuarterCarParameters.from_table()
    values = check_values(values or start_values(params))
    rows = {}
    for name, value, _, _, metrics in _panel(params, values, points):
        rows[f"{name} = {value:g} {SLIDERS[name][3]}"] = {"variable": name, "value": value, **metrics}
    return pd.DataFrame(rows).T


def small_multiples(params=None, values=None, signal="zs_acc_Wk", points=3):
    """The static panel: one row per design variable, its response at ``points`` values across
    its slider, the others at ``values`` (default :func:`start_values`)."""
    params = params or QuarterCarParameters.from_table()
    values = check_values(values or start_values(params))
    label = dict(SIGNALS)[signal]
    fig, axes = plt.subplots(len(VARIABLES), 1, figsize=(7, 1.7 * len(VARIABLES)), sharex=True)
    axes = dict(zip(VARIABLES, axes))
    counts = dict.fromkeys(VARIABLES, 0)
    for name, value, t, signals, metrics in _panel(params, values, points):
        ax, k, unit = axes[name], counts[name], SLIDERS[name][3]
        counts[name] += 1
        if signals is None:
            ax.plot([], [], color=f"C{k}", label=f"{name} = {value:g} {unit}: unstable")
            continue
        ax.plot(t, signals[signal], color=f"C{k}", linewidth=1.0,
                label=f"{name} = {value:g} {unit} (a_w {metrics['a_w [m/s²]']:.3f})")
    for name, ax in axes.items():
        ax.legend(loc="upper right", fontsize=7)
        ax.set_ylabel(name)
    ax.set_xlabel("time [s]")
    fig.suptitle(f"{label}: each variable across its range, the others held", fontsize=10)
    return fig
