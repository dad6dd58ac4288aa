"""What ``st_turbine`` hands to the shared block loop (sims.core.block_loop): st_lp's Jacobian block
solve extended by the plant's diagonal, the monitors, the fault rows, and the plant's own online metrics
(``N_EXTRA_ACCUMULATORS``, ``extra_*``: peak speed, time above the trip setting, trip, energy let through,
swings at hold). The physics is in ``rhs.py``."""
import math

from ...components._jit import jit
from ...core import metrics as M
from ..st_lp import hooks as valve_hooks
from ..st_lp import rhs as valve
from .rhs import (
    FR, IX, N_DERIVED, N_OUTPUTS, N_PARAMS, N_STATES, OUTPUT_NAMES, VALVE_ROWS, actuator_inputs, derive,
    initial_state, numerically_sound, outputs, rhs, steam_flow, valve_states, w_factor_plant, w_solve_plant,
)

# Typical magnitude of each state: st_lp's ten, then speed and power 1e-3 pu (atol 5e-9 pu: the energy
# balance to 1e-6), the PI integrator, ESV travel and trip progress 1e-2, the constant load reference.
STATE_SCALE = valve_hooks.STATE_SCALE + (1e-3, 1e-3, 1e-2, 1e-2, 1e-2, 1.0)
STROKE_ROW = IX.stroke_m
COMMAND_OUTPUT = OUTPUT_NAMES.index("load_fraction")  # the block loop logs the command channel here: the load
FAULT_ROWS = FR

# Settings after the tracking ones (sims.core.metrics.SETTINGS), filled by metric_settings in __init__.py.
S_EVENT = len(M.SETTINGS)       # time of the load change (rejection) [s], -1: none
S_WINDOW = S_EVENT + 1          # start of the settled window of the swing metrics [s]
PLANT_SETTINGS = (("event_time_s", -1.0), ("window_start_s", 0.0))

# The plant's accumulators (after the tracking ones).
(X_PEAK, X_ABOVE, X_TRIPPED, X_ENERGY, X_ENERGY_AT_PEAK, X_POWER_MIN, X_POWER_MAX, X_SPEED_MIN, X_SPEED_MAX,
 X_FINAL_SPEED, X_ESV_MIN) = range(11)
N_EXTRA_ACCUMULATORS = 11
PLANT_METRICS = (
    ("peak_speed_pct", "%", "highest rotor speed, % of rated"),
    ("time_above_trip_s", "s", "time the speed spent above the overspeed trip setting"),
    ("overspeed_trip", "1", "1: the speed reached the trip setting, so the trip and the ESV were needed"),
    ("energy_let_through_mj", "MJ", "steam energy at the shaft from the load change to the speed peak (NaN: no load change)"),
    ("load_swing_pct", "%", "max - min of the mechanical power in the settled window, % of rating (hunting)"),
    ("speed_swing_pct", "%", "max - min of the speed in the settled window, % of rated"),
    ("final_speed_pct", "%", "speed at the end of the test, % of rated"),
    ("esv_travel_min", "1", "smallest ESV travel reached (1 open, 0 shut): a partial-stroke test's result"),
)


@jit
def w_factor(gh, j, c):
    return w_factor_plant(gh, j, c)


@jit
def w_solve(fac, r):
    return w_solve_plant(fac, r)


@jit
def project(blk, lane, stride, y):
    return y


@jit
def monitor(blk, lane, stride, t, load, supply_channel, s):
    """st_lp's monitors at the command the governor sends (rod position, LVDT reading, rod velocity,
    |p_sec - calibrated I/H map|), and the steam flow of the valve and the ESV in series."""
    command, _supply, _dump, _tripped = actuator_inputs(blk, lane, stride, supply_channel, s)
    shifted = lane + VALVE_ROWS * stride
    vs = valve_states(s)
    return (s[5], valve_hooks.measured_position(blk, shifted, stride, t, vs), s[6],
            abs(s[0] - valve.nominal_secondary_pressure(blk, shifted, stride, command)), steam_flow(blk, lane, stride, s))


@jit
def command_delay(blk, lane, stride):
    """0: the profile's command channel is the load, which is not delayed (st_lp's command_delay_s does not
    apply: the governor's command is a state of the loop)."""
    return 0.0


@jit
def extra_start(blk, lane, stride, acc, s):
    for k in range(N_EXTRA_ACCUMULATORS):
        blk[acc + k * stride] = 0.0
    blk[acc + X_PEAK * stride] = s[10]
    blk[acc + X_POWER_MIN * stride] = math.inf
    blk[acc + X_POWER_MAX * stride] = -math.inf
    blk[acc + X_SPEED_MIN * stride] = math.inf
    blk[acc + X_SPEED_MAX * stride] = -math.inf
    blk[acc + X_FINAL_SPEED * stride] = s[10]
    blk[acc + X_ESV_MIN * stride] = s[13]


@jit
def extra_update(blk, lane, stride, acc, settings, t0, t1, s0, s1):
    """The plant's accumulators over one accepted step [t0, t1] (s0, s1: the states at its ends)."""
    w0, w1 = s0[10], s1[10]
    trip_speed = blk[IX.overspeed_trip_fraction * stride + lane]
    blk[acc + X_ABOVE * stride] += M.time_above(t0, t1, w0, w1, trip_speed)
    if s1[14] > 0.0 or w1 >= trip_speed:
        blk[acc + X_TRIPPED * stride] = 1.0
    event = settings[S_EVENT]
    if event >= 0.0:
        blk[acc + X_ENERGY * stride] += M.integral_after(t0, t1, s0[11], s1[11], event) * (
            blk[IX.rated_power_w * stride + lane] * 1e-6)
    if w1 > blk[acc + X_PEAK * stride]:
        blk[acc + X_PEAK * stride] = w1
        blk[acc + X_ENERGY_AT_PEAK * stride] = blk[acc + X_ENERGY * stride]
    start = settings[S_WINDOW]
    M.window_extremes(blk, acc + X_POWER_MIN * stride, acc + X_POWER_MAX * stride, t0, start, s1[11])
    M.window_extremes(blk, acc + X_SPEED_MIN * stride, acc + X_SPEED_MAX * stride, t0, start, w1)
    blk[acc + X_FINAL_SPEED * stride] = w1
    if s1[13] < blk[acc + X_ESV_MIN * stride]:
        blk[acc + X_ESV_MIN * stride] = s1[13]


@jit
def extra_finalize(blk, acc, stride, settings, t_end, out, col):
    """PLANT_METRICS into out[M.N_METRICS:, col] (NaN if the lane failed numerically)."""
    failed = blk[acc - (M.N_ACCUMULATORS - M.A_FAILED) * stride] > 0.0
    values = (100.0 * blk[acc + X_PEAK * stride], blk[acc + X_ABOVE * stride], blk[acc + X_TRIPPED * stride],
              blk[acc + X_ENERGY_AT_PEAK * stride] if settings[S_EVENT] >= 0.0 else math.nan,
              100.0 * (blk[acc + X_POWER_MAX * stride] - blk[acc + X_POWER_MIN * stride]),
              100.0 * (blk[acc + X_SPEED_MAX * stride] - blk[acc + X_SPEED_MIN * stride]),
              100.0 * blk[acc + X_FINAL_SPEED * stride], blk[acc + X_ESV_MIN * stride])
    for k in range(len(values)):
        out[M.N_METRICS + k, col] = math.nan if failed else values[k]
