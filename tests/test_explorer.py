"""The explorer (explorer.py): its response is the study's own (same a_w as the CB objective),
a quick update draws the same picture as a full redraw, the sliders drive it, and values
outside a slider's range are refused with the range."""
import io

import numpy as np
import pytest

from suspension_helpers import explorer
from suspension_helpers.objectives import QuarterCarCB
from suspension_helpers.roads import RoadSettings, quarter_car_road


def pixels(png: bytes) -> np.ndarray:
    from PIL import Image

    with Image.open(io.BytesIO(png)) as image:
        return np.asarray(image.convert("RGB"), dtype=float)


def test_response_matches_the_cb_objectives_comfort():
    values = {**explorer.start_values(), "kp": 20000.0, "ki": 5000.0, "kd": 1500.0}
    t, signals, metrics = explorer.response(values)
    settings = RoadSettings().replace(horizon=float(t[-1]))
    objective = QuarterCarCB(("ks", "cs", "kp", "ki", "kd"), road=quarter_car_road(settings))
    f = objective.evaluate([[values[v] for v in ("ks", "cs", "kp", "ki", "kd")]]).f[0]
    assert metrics["a_w [m/s²]"] == pytest.approx(f, rel=1e-12)
    assert metrics["peak travel [m]"] == pytest.approx(np.abs(signals["travel_qc"]).max())


def test_the_explorer_uses_the_studys_horizon():
    """The same design has the same a_w in the explorer as in notebooks 02, 03 and 07 (the
    study's default road and 10 s horizon; the explorer once cut it at 7 s)."""
    values = explorer.start_values()
    t, _, metrics = explorer.response(values)
    assert t[-1] == pytest.approx(RoadSettings().horizon, abs=RoadSettings().dt)
    objective = QuarterCarCB(("ks", "cs", "kp", "ki", "kd"), road=quarter_car_road())
    f = objective.evaluate([[values[v] for v in ("ks", "cs", "kp", "ki", "kd")]]).f[0]
    assert metrics["a_w [m/s²]"] == pytest.approx(f, rel=1e-12)


def test_on_a_random_road_a_w_is_the_exact_stationary_value():
    """road = an ISO 8608 class: a_w is the Lyapunov value of random_roads for this design,
    and the 20 s record (one period of its profile) comes close to it."""
    from suspension_helpers import ride_response
    from suspension_helpers.models import quarter_car

    values = {**explorer.start_values(), "road": "C", "road_speed": 20.0, "kp": 10000.0}
    t, signals, metrics = explorer.response(values)
    design = {v: values[v] for v in ("ks", "cs", "kp", "ki", "kd")}
    exact = ride_response.stationary_response(quarter_car(**design), "C", 20.0)
    assert metrics["a_w [m/s²]"] == pytest.approx(exact.a_w[0], rel=1e-12)
    assert metrics["a_w of this record [m/s²]"] == pytest.approx(exact.a_w[0], rel=0.25)
    assert t[-1] == pytest.approx(explorer.RANDOM_ROAD_SECONDS, abs=0.01)
    live = explorer.QuarterCarExplorer(values=values)
    assert "ISO 8608 class C at 20 m/s" in live.title.get_text()


def test_a_quick_update_draws_what_a_full_redraw_draws():
    live = explorer.QuarterCarExplorer()
    live.update(kp=float(live.values["kp"]) * 1.02)           # small move: no redraw of the axes
    fresh = explorer.QuarterCarExplorer(values=live.values)   # drawn from scratch
    a, b = pixels(live.png), pixels(fresh.png)
    assert a.shape == b.shape
    assert np.sqrt(np.mean((a - b) ** 2)) < 1.0               # 0-255 scale


def test_an_unstable_design_says_so():
    """A large integral gain with no proportional or derivative action and little damping
    destabilises the loop (the integral's phase lag); the figure says so instead of drawing."""
    live = explorer.QuarterCarExplorer()
    live.update(ks=15000.0, cs=400.0, kp=0.0, kd=0.0, ki=150000.0)
    assert live.metrics == {"stable": False}
    assert "unstable" in live.title.get_text()
    assert np.isnan(live.lines["travel_qc"].get_ydata()).all()


def test_the_sliders_drive_the_explorer():
    live = explorer.QuarterCarExplorer()
    widget = explorer.explorer_widget(live)
    sliders = {s.description.split(" ")[0]: s for s in widget.children[0].children}
    assert set(sliders) == set(explorer.SLIDERS) | {"road"}
    before = live.png
    sliders["cs"].value = 3000.0
    assert live.values["cs"] == 3000.0
    image = widget.children[1].children[0]
    assert image.value == live.png and live.png != before


def test_static_panel_and_sweep_cover_every_variable():
    table = explorer.variable_sweep(points=2)
    assert list(table.variable.unique()) == list(explorer.VARIABLES)
    assert len(table) == 2 * len(explorer.VARIABLES)
    fig = explorer.small_multiples(points=2)
    assert len(fig.axes) == len(explorer.VARIABLES)


@pytest.mark.parametrize("values, message", [
    ({"kp": -1.0}, "kp must be a number in [0, 150000] N/m; got -1.0"),
    ({"road_speed": 0.0}, "road_speed must be a number in [0.5, 20] m/s; got 0.0"),
    ({"ks": True}, "ks must be a number in [15000, 80000] N/m; got True"),
    ({"mass": 300.0}, "unknown explorer value(s) ['mass']"),
    ({"road": "Z"}, "road must be one of ('bump', 'A', 'B', 'C', 'D', 'E', 'F', 'G', 'H') (the bump, "
                    "or an ISO 8608 class); got 'Z'"),
    ({"road": None}, "road must be one of"),
])
def test_values_outside_the_sliders_are_refused(values, message):
    with pytest.raises(ValueError) as err:
        explorer.check_values(values)
    assert message in str(err.value)
