"""Right-hand side of ``st_turbine``: the st_lp actuator in closed loop with its turbine and governor.

States (per variant): st_lp's ten (sims/models/st_lp/rhs.py, unchanged) and the plant's six:

====  =====================  =====  =============================================================
 0-9  st_lp's states         SI     I/H, spool, chambers, rod, LVDT lag, friction bristles
 10   speed                  pu     rotor speed omega, per unit of rated speed
 11   mechanical_power       pu     steam power at the shaft P_m (steam-chest lag output), per unit of rating
 12   governor_integral      1      PI integrator, in valve-command fraction
 13   esv_travel             1      emergency stop valve travel (1 open, 0 shut)
 14   trip                   1      trip progress: 0 before the trip, rises to 1 over trip_dump_opening_s
                                    and stays there (the trip is latched)
 15   load_reference         pu     governor load set point P_ref (constant: the power at the start)
====  =====================  =====  =============================================================

Equations (per unit on rated power and speed; Kundur, Power System Stability and Control, 1994,
sec. 3.9 and 9.1-9.2; IEEE PES-TR1 2013, TGOV1):

- rotor: 2 H omega d(omega)/dt = P_m - P_e - P_loss, so that d/dt (H omega^2) = P_m - P_e - P_loss is the
  energy balance exactly (1/2 J w^2 = H omega^2 in per unit of rated power x seconds);
  P_loss = c_f omega^2 + c_w omega^3 (bearings and gear; windage);
- electrical load: P_e = L (1 + D (omega - 1)), L the profile's load channel [pu] (0 after a full rejection);
- steam path: T_CH dP_m/dt = P_full q - P_m, q = q_cv(y) q_esv: the control valve's shutters
  (st_lp's steam_fraction of the rod position) in series with the ESV (min(travel / travel_full, 1));
  the steam in the chest keeps expanding through the turbine after the valves have shut;
- governor: e = omega_ref - omega - R (P_m - P_ref) (speed droop fed back from the steam power, i.e. the
  first-stage pressure, so the steady speed falls by R per unit of power), u = clip(K_p e + x_i, 0, 1),
  dx_i/dt = K_i e + (u - u_raw) / T_aw (back-calculation anti-windup), command = 4 + 16 u mA;
- overspeed trip: once omega exceeds the trip setting the trip progress rises to 1 over trip_dump_opening_s
  and latches: the command drops to 4 mA, the actuator's dump valve opens and its supply collapses (as
  st_lp's ``trip`` profile), and the ESV demand goes to 0;
- ESV: follows its demand (1 - the profile's dump channel, a partial-stroke test; 0 on a trip) with the
  positioner lag, closing at most at 1 / esv_closure_time_s x (1 - esv_failure share x severity), opening at
  most at 1 / esv_opening_time_s.

The profile's channels mean (sims.profiles.plant): command channel = electrical load L [pu], supply
channel = the actuator's oil supply factor, dump channel = ESV test demand (closing fraction).

Buffer layout: this model's rows first, then st_lp's parameter rows and derived rows, then this model's
derived rows. st_lp's functions read row i at ``blk[i * stride + lane]``; called with the lane shifted by
VALVE_ROWS x stride they read their own rows, so st_lp's physics is reused as is, not copied.
"""
from collections import namedtuple
from pathlib import Path

from ...components._jit import jit
from ...core.stepping import all_finite
from ...faults import fault_rows, fill_inverse_ramps, inverse_ramp_names, level_at
from ...parameters import ParameterTable, read_table, row_index
from ..st_lp import hooks as valve_hooks
from ..st_lp import rhs as valve

OWN = read_table("st_turbine", Path(__file__).with_name("parameters.csv"))  # the plant's own rows
VALVE_ROWS = len(OWN)  # st_lp's rows start here: its functions are called at lane + VALVE_ROWS * stride
TABLE = ParameterTable("st_turbine", OWN.parameters + valve.TABLE.parameters,
                       {**OWN.fault_families, **valve.TABLE.fault_families}, OWN.notes)
FAULT_FAMILIES = TABLE.fault_families
IX = TABLE.index
N_PARAMS = len(TABLE)
STATE_NAMES = ("p_sec_pa", "spool_position_m", "spool_velocity_m_s", "p1_pa", "p2_pa", "position_m", "velocity_m_s", "lvdt_state_m",
               "spool_bristle_m", "rod_bristle_m", "speed_fraction", "mechanical_power_fraction", "governor_integral_fraction",
               "esv_travel_fraction", "trip_fraction", "load_reference_fraction")
N_STATES = len(STATE_NAMES)
N_VALVE_STATES = valve.N_STATES

OWN_DERIVED = inverse_ramp_names(OWN.fault_families) + ("inv_two_h", "inv_chest_tau", "inv_esv_positioner_tau")
DERIVED_NAMES = valve.DERIVED_NAMES + OWN_DERIVED
N_DERIVED = len(DERIVED_NAMES)
DX = row_index("derived", DERIVED_NAMES)
FR_OWN = fault_rows(IX, OWN.fault_families, N_PARAMS + DX.inv_ramp_esv_failure)
# Every family's rows in this buffer (the block loop lands steps on their onsets): the plant's, then st_lp's shifted.
FR = namedtuple("FaultRows", list(FAULT_FAMILIES))(
    *(list(FR_OWN) + [tuple(r + VALVE_ROWS for r in rows) for rows in valve.FR]))

TRIP_COMMAND_SHARE = 0.02   # the command is at 4 mA once the trip has progressed 2 % (1 ms of a 50 ms dump)
TRIP_LATCH_GAIN = 1e9       # any trip progress latches the trip (min(trip x gain, 1) = 1 from 1e-9 on)
TRIP_END_GAIN = 200.0       # the progress slows over its last 0.5 % so that it settles on 1 without overshoot
SPEED_FLOOR = 0.05          # pu: the swing equation's 1/omega is bounded (the model is not for run-up)

OUTPUT_NAMES = tuple("governor_command_ma" if n == "command_ma" else n for n in valve.OUTPUT_NAMES) + (
    "speed_fraction", "mechanical_power_fraction", "electrical_power_fraction", "loss_power_fraction",
    "steam_flow_total_fraction", "esv_travel_fraction", "trip_fraction", "governor_demand_fraction", "load_fraction",
)
N_OUTPUTS = len(OUTPUT_NAMES)

for _name in valve.TABLE.names:  # the layout the shifted lane relies on
    assert getattr(IX, _name) == VALVE_ROWS + getattr(valve.IX, _name)


@jit
def _p(blk, lane, stride, i):
    return blk[i * stride + lane]


@jit
def derive(blk, lane, stride):
    """st_lp's derived rows (at its shifted lane), then the plant's."""
    valve.derive(blk, lane + VALVE_ROWS * stride, stride)
    fill_inverse_ramps(blk, lane, stride, FR_OWN)
    base = N_PARAMS * stride + lane
    blk[base + DX.inv_two_h * stride] = 0.5 / _p(blk, lane, stride, IX.inertia_constant_s)
    blk[base + DX.inv_chest_tau * stride] = 1.0 / _p(blk, lane, stride, IX.steam_chest_time_constant_s)
    blk[base + DX.inv_esv_positioner_tau * stride] = 1.0 / _p(blk, lane, stride, IX.esv_positioner_time_s)


@jit
def losses(blk, lane, stride, speed):
    """Friction and windage loss [pu of rating] at speed [pu]."""
    return (_p(blk, lane, stride, IX.bearing_friction_loss_fraction) * speed * speed
            + _p(blk, lane, stride, IX.windage_loss_fraction) * speed * speed * speed)


@jit
def electrical_power(blk, lane, stride, load, speed):
    """Electrical load [pu]: the load channel with its frequency damping D (Kundur sec. 11.1.3)."""
    return max(load, 0.0) * (1.0 + _p(blk, lane, stride, IX.load_damping_factor) * (speed - 1.0))


@jit
def governor(blk, lane, stride, s):
    """(u_raw, u, e): PI output before and after the command limits [fraction], speed error with droop [pu]."""
    speed, power, integral, ref = s[10], s[11], s[12], s[15]
    e = (_p(blk, lane, stride, IX.governor_speed_reference_fraction) - speed
         - _p(blk, lane, stride, IX.governor_droop_fraction) * (power - ref))
    closed = _p(blk, lane, stride, IX.governor_closed_loop_switch)
    u_raw = closed * _p(blk, lane, stride, IX.governor_proportional_coefficient) * e + integral
    return u_raw, min(max(u_raw, 0.0), 1.0), e


@jit
def actuator_inputs(blk, lane, stride, supply_channel, s):
    """(command [mA], supply factor, dump opening, trip command share) the actuator sees: the governor's
    command unless the trip has fired, then 4 mA, its supply collapsing and its dump valve opening."""
    trip = s[14]
    _u_raw, u, _e = governor(blk, lane, stride, s)
    tripped = min(trip / TRIP_COMMAND_SHARE, 1.0)
    return 4.0 + 16.0 * u * (1.0 - tripped), supply_channel * (1.0 - trip), trip, tripped


@jit
def steam_flow(blk, lane, stride, s):
    """Steam flow [fraction of full flow] of the control valve's shutters and the ESV in series."""
    valve_flow = valve.steam_fraction(blk, lane + VALVE_ROWS * stride, stride, s[5])
    esv_flow = min(max(s[13], 0.0) / _p(blk, lane, stride, IX.esv_full_flow_travel_fraction), 1.0)
    return valve_flow * esv_flow


@jit
def valve_states(s):
    return (s[0], s[1], s[2], s[3], s[4], s[5], s[6], s[7], s[8], s[9])


@jit
def rhs(blk, lane, stride, t, load, supply_channel, esv_test, s):
    """Time derivatives of the 16 states, the Jacobian diagonal and st_lp's couplings (hooks.w_factor).

    ``load``, ``supply_channel``, ``esv_test``: the profile's three channels (module docstring)."""
    def p(i):
        return blk[i * stride + lane]
    def d(i):
        return blk[(N_PARAMS + i) * stride + lane]
    speed, power, _integral, esv, trip = s[10], s[11], s[12], s[13], s[14]
    command, supply, dump, tripped = actuator_inputs(blk, lane, stride, supply_channel, s)
    f_v, j_v, c_v = valve.rhs(blk, lane + VALVE_ROWS * stride, stride, t, command, supply, dump, valve_states(s))

    # --- rotor (swing equation, energy form) ---------------------------------------------------------
    w = max(speed, SPEED_FLOOR)
    p_e = electrical_power(blk, lane, stride, load, speed)
    inv_two_h_w = d(DX.inv_two_h) / w
    f_speed = (power - p_e - losses(blk, lane, stride, speed)) * inv_two_h_w
    j_speed = -(max(load, 0.0) * p(IX.load_damping_factor) + 2.0 * p(IX.bearing_friction_loss_fraction) * w
                + 3.0 * p(IX.windage_loss_fraction) * w * w) * inv_two_h_w

    # --- steam chest ---------------------------------------------------------------------------------
    inv_tch = d(DX.inv_chest_tau)
    f_power = (p(IX.full_flow_power_fraction) * steam_flow(blk, lane, stride, s) - power) * inv_tch

    # --- governor PI with anti-windup ------------------------------------------------------------------
    u_raw, u, e = governor(blk, lane, stride, s)
    closed = p(IX.governor_closed_loop_switch)
    f_integral = closed * (p(IX.governor_integral_rate_1_s) * e + (u - u_raw) / p(IX.governor_antiwindup_time_s))

    # --- ESV: positioner inside its rate limits; esv_failure slows (severity 1: stops) its closing ------
    s_esv = level_at(blk, lane, stride, t, FR_OWN.esv_failure)
    demand = (1.0 - esv_test) * (1.0 - tripped)
    close_rate = (1.0 - s_esv * p(IX.esv_failure_speed_share)) / p(IX.esv_closure_time_s)
    track = (demand - esv) * d(DX.inv_esv_positioner_tau)
    f_esv = min(max(track, -close_rate), 1.0 / p(IX.esv_opening_time_s))
    j_esv = -d(DX.inv_esv_positioner_tau) if f_esv == track else 0.0

    # --- overspeed trip, latched ----------------------------------------------------------------------------
    signal = min(max((speed - p(IX.overspeed_trip_fraction)) / p(IX.overspeed_detection_band_fraction), 0.0), 1.0)
    firing = max(signal, min(trip * TRIP_LATCH_GAIN, 1.0))
    ending = min((1.0 - trip) * TRIP_END_GAIN, 1.0)
    f_trip = firing * ending / p(IX.trip_dump_opening_s)
    j_trip = -firing * TRIP_END_GAIN / p(IX.trip_dump_opening_s) if ending < 1.0 else 0.0

    f = f_v + (f_speed, f_power, f_integral, f_esv, f_trip, 0.0)
    j = j_v + (min(j_speed, 0.0), -inv_tch, 0.0, j_esv, j_trip, 0.0)
    return f, j, c_v


@jit
def outputs(blk, lane, stride, t, load, supply_channel, esv_test, s):
    """Measured and derived signals at one instant (OUTPUT_NAMES order)."""
    command, supply, dump, _tripped = actuator_inputs(blk, lane, stride, supply_channel, s)
    o = valve.outputs(blk, lane + VALVE_ROWS * stride, stride, t, command, supply, dump, valve_states(s))
    speed = s[10]
    _u_raw, u, _e = governor(blk, lane, stride, s)
    return o + (speed, s[11], electrical_power(blk, lane, stride, load, speed), losses(blk, lane, stride, speed),
                steam_flow(blk, lane, stride, s), s[13], s[14], u, load)


@jit
def initial_state(blk, lane, stride, load, supply_factor):
    """Steady state at the profile's initial load: rated speed (the load reference is the power at the
    start), the valve at the position whose steam flow gives that power (st_lp's shutter curve inverted by
    bisection), the PI integrator at that command, the ESV open, no trip."""
    def p(i):
        return blk[i * stride + lane]
    speed = p(IX.governor_speed_reference_fraction)
    power = electrical_power(blk, lane, stride, load, speed) + losses(blk, lane, stride, speed)
    flow = min(power / p(IX.full_flow_power_fraction), 1.0)
    stroke = p(IX.stroke_m)
    lo = 0.0
    hi = stroke
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if valve.steam_fraction(blk, lane + VALVE_ROWS * stride, stride, mid) < flow:
            lo = mid
        else:
            hi = mid
    u0 = 0.5 * (lo + hi) / stroke
    sv = valve.initial_state(blk, lane + VALVE_ROWS * stride, stride, 4.0 + 16.0 * u0, supply_factor)
    return sv + (speed, power, u0, 1.0, 0.0, power)


@jit
def numerically_sound(blk, lane, stride, s):
    """st_lp's checks, and a finite speed between 0 and 3 pu and an ESV travel within [-0.01, 1.01]."""
    ok = valve.numerically_sound(blk, lane + VALVE_ROWS * stride, stride, valve_states(s)) and all_finite(s)
    if not (0.0 < s[10] < 3.0) or s[13] < -0.01 or s[13] > 1.01:
        ok = False
    return ok


@jit
def w_factor_plant(gh, j, c):
    """st_lp's factor of W = I - gh A for its states, and the diagonal of the plant's."""
    return (valve_hooks.w_factor(gh, j[0:10], c), 1.0 / (1.0 - gh * j[10]), 1.0 / (1.0 - gh * j[11]),
            1.0 / (1.0 - gh * j[12]), 1.0 / (1.0 - gh * j[13]), 1.0 / (1.0 - gh * j[14]), 1.0 / (1.0 - gh * j[15]))


@jit
def w_solve_plant(fac, r):
    fv, a, b, c, d, e, g = fac
    return valve_hooks.w_solve(fv, r[0:10]) + (r[10] * a, r[11] * b, r[12] * c, r[13] * d, r[14] * e, r[15] * g)
