"""What ``st_lp`` hands to the shared block loop (sims.core.block_loop): its Jacobian approximation
and block solve, its monitor signals and its event times. The physics is in ``rhs.py``."""
from ...components._jit import jit
from ...components.fault import fault_events as fault_event_times
from ...components.fault import fault_level
from ...core.ros2 import arrowhead_solve
from .rhs import (
    OUTPUT_NAMES, D_INV_RAMP, IX, N_DERIVED, N_OUTPUTS, N_PARAMS, N_STATES, derive, initial_state, nominal_secondary_pressure,
    numerically_sound, outputs, rhs,
)

# Typical magnitude of each state [Pa, m, m/s, Pa, Pa, m, m/s, m]: the scale of atol and of the reference's atol.
STATE_SCALE = (1e5, 1e-2, 1e-1, 1e5, 1e5, 1e-2, 1e-1, 1e-2)
STROKE_ROW = IX.stroke_m
COMMAND_OUTPUT = OUTPUT_NAMES.index("command_ma")  # the logged (sent) command: before the transport delay
FAULT_SEVERITIES = (IX.fault_contamination_friction_severity, IX.fault_spool_sticking_severity, IX.fault_spring_loss_severity,
                    IX.fault_leakage_severity, IX.fault_decalibration_severity)
FAULT_ONSETS = (IX.fault_contamination_friction_onset_s, IX.fault_spool_sticking_onset_s, IX.fault_spring_loss_onset_s,
                IX.fault_leakage_onset_s, IX.fault_decalibration_onset_s)
FAULT_RAMPS = (IX.fault_contamination_friction_ramp_s, IX.fault_spool_sticking_ramp_s, IX.fault_spring_loss_ramp_s,
               IX.fault_leakage_ramp_s, IX.fault_decalibration_ramp_s)


@jit
def w_factor(gh, j, c):
    """W = I - gh A, A = the Jacobian diagonal j plus the (p1, p2, v) arrowhead c (sims.core.ros2)."""
    return (1.0 / (1.0 - gh * j[0]), 1.0 / (1.0 - gh * j[2]), 1.0 / (1.0 - gh * j[3]), 1.0 / (1.0 - gh * j[4]),
            1.0 - gh * j[6], 1.0 / (1.0 - gh * j[7]), -gh * c[0], -gh * c[1], -gh * c[2], -gh * c[3])


@jit
def w_solve(fac, r):
    w0, w2, ia1, ia2, a3, w7, w13, w23, w31, w32 = fac
    x3, x4, x6 = arrowhead_solve(ia1, ia2, a3, w13, w23, w31, w32, r[3], r[4], r[6])
    return (r[0] * w0, r[1], r[2] * w2, x3, x4, r[5], x6, r[7] * w7)


@jit
def project(blk, lane, stride, y):
    return y


@jit
def measured_position(blk, lane, stride, t, s):
    """LVDT reading [m]: the lag state (or the rod position without a lag) plus offset and decalibration."""
    level = fault_level(t, blk[IX.fault_decalibration_severity * stride + lane],
                        blk[IX.fault_decalibration_onset_s * stride + lane],
                        blk[(N_PARAMS + D_INV_RAMP + 4) * stride + lane])
    y = s[7] if blk[IX.lvdt_time_constant_s * stride + lane] > 0.0 else s[5]
    return y + blk[IX.lvdt_offset_m * stride + lane] + level * blk[IX.decal_lvdt_offset_m * stride + lane]


@jit
def monitor(blk, lane, stride, t, command_ma, supply_factor, s):
    """(measured position [m], rod velocity [m/s], |p_sec - calibrated I/H map| [Pa]) for the metrics."""
    return (measured_position(blk, lane, stride, t, s), s[6],
            abs(s[0] - nominal_secondary_pressure(blk, lane, stride, command_ma)))


@jit
def fault_events(blk, lane, stride):
    """Onset and ramp end of each present fault family [s] (the steps land on them)."""
    def p(i):
        return blk[i * stride + lane]
    a0, b0 = fault_event_times(p(FAULT_SEVERITIES[0]), p(FAULT_ONSETS[0]), p(FAULT_RAMPS[0]))
    a1, b1 = fault_event_times(p(FAULT_SEVERITIES[1]), p(FAULT_ONSETS[1]), p(FAULT_RAMPS[1]))
    a2, b2 = fault_event_times(p(FAULT_SEVERITIES[2]), p(FAULT_ONSETS[2]), p(FAULT_RAMPS[2]))
    a3, b3 = fault_event_times(p(FAULT_SEVERITIES[3]), p(FAULT_ONSETS[3]), p(FAULT_RAMPS[3]))
    a4, b4 = fault_event_times(p(FAULT_SEVERITIES[4]), p(FAULT_ONSETS[4]), p(FAULT_RAMPS[4]))
    return (a0, b0, a1, b1, a2, b2, a3, b3, a4, b4)


@jit
def command_delay(blk, lane, stride):
    return blk[IX.command_delay_s * stride + lane]
