"""``st_turbine``: the st_lp actuator in closed loop, a plant around it (issue 17).

8 MW cogeneration steam turbine-generator: rotor (inertia constant H, friction and windage), steam chest
(the TGOV1 / Kundur non-reheat structure), generator load with load rejection, a speed-droop governor with
PI making the actuator's 4-20 mA command, and overspeed protection: a latched trip at 110 % that trips the
actuator (command to 4 mA, dump valve open, supply collapsing) and closes an emergency stop valve in series.
The physics and the sources are in rhs.py and docs/models/st_turbine.md.
"""
import numpy as np

from ...core import metrics as M
from ...core import tracking
from ...parameters import InputError
from ...profiles import plant as plant_profiles
from ..registry import declare_model
from .hooks import PLANT_METRICS, PLANT_SETTINGS
from .rhs import TABLE

# The tracking metrics compare the rod with the command channel, which for a plant is the load: only
# these of them keep their meaning (hunting, monitors, final positions).
TRACKING_METRICS_KEPT = ("limit_cycle_reversals", "position_alarm_time_s", "pressure_alarm_time_s",
                         "final_position_m", "final_measured_position_m")


def metric_settings(profile, overrides=None, where="metrics") -> np.ndarray:
    """The tracking settings (sims.core.tracking; no step or trip marker: the plant's events are its
    own), then the plant's: the load change and the settled window of the profile."""
    overrides = dict(overrides or {})
    plant = {name: overrides.pop(name, None) for name, _default in PLANT_SETTINGS}
    base = tracking.metric_settings(profile, overrides, where)
    base[M.S_STEP_T] = -1.0
    base[M.S_TRIP_T] = -1.0
    values = [profile.event_time_s, profile.window_start_s]
    for k, (name, _default) in enumerate(PLANT_SETTINGS):
        if plant[name] is not None:
            values[k] = float(plant[name])
    return np.concatenate([base, np.array(values, dtype=np.float64)])


def metric_applicable(metric: str, profile) -> str | None:
    """None if the metric means something on this profile, else why not."""
    if metric in M.METRIC_NAMES and metric not in TRACKING_METRICS_KEPT:
        return "the plant's command channel is the load: the actuator's command comes from the governor"
    if metric == "energy_let_through_mj" and profile.event_time_s < 0:
        return "it has no load change"
    return None


MODEL = declare_model(
    __name__,
    description="8 MW steam turbine-generator with governor and overspeed protection around the st_lp actuator",
    default_dt_s=5e-4,
    table=TABLE,
    metrics=M.METRICS + PLANT_METRICS,
    profiles=plant_profiles,
    metric_settings=metric_settings,
    metric_applicable=metric_applicable,
    embeds=("st_lp",),  # the actuator's table is inside this one: a programme may bench the actuator alone
    default_tolerance=1e-6,  # the st_lp actuator inside, with its friction that sticks (sims/models/st_lp/__init__.py)
)
