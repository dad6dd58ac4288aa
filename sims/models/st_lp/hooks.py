"""What ``st_lp`` hands to the shared block loop (sims.core.block_loop): its Jacobian approximation
and block solve, its monitor signals and its event times. The physics is in ``rhs.py``."""
from ...components._jit import jit
from ...core.ros2 import arrowhead3_solve, block2_solve
from ...faults import level_at
from .rhs import (
    FR,
    OUTPUT_NAMES, IX, N_DERIVED, N_OUTPUTS, N_PARAMS, N_STATES, derive, initial_state, nominal_secondary_pressure,
    numerically_sound, outputs, rhs, steam_fraction,
)

# Typical magnitude of each state [Pa, m, m/s, Pa, Pa, m, m/s, m, m, m]: the scale of atol and of the
# reference's atol. The bristles' is their presliding displacement (rows friction_presliding_displacement_*).
STATE_SCALE = (1e5, 1e-2, 1e-1, 1e5, 1e5, 1e-2, 1e-1, 1e-2, 2e-6, 2e-5)
STROKE_ROW = IX.stroke_m
COMMAND_OUTPUT = OUTPUT_NAMES.index("command_ma")  # the logged (sent) command: before the transport delay
FAULT_ROWS = FR  # the block loop lands steps on each present fault's onset and ramp end (sims.faults)


@jit
def w_factor(gh, j, c):
    """W = I - gh A, A = the Jacobian diagonal j, the rod's arrowhead (hub v; spokes p1, p2, z_rod) and the
    spool's (v_s, z_s) block, the couplings c of rhs (sims.core.ros2)."""
    return (1.0 / (1.0 - gh * j[0]), 1.0 - gh * j[2], 1.0 / (1.0 - gh * j[3]), 1.0 / (1.0 - gh * j[4]),
            1.0 - gh * j[6], 1.0 / (1.0 - gh * j[7]), 1.0 - gh * j[8], 1.0 / (1.0 - gh * j[9]),
            -gh * c[0], -gh * c[1], -gh * c[2], -gh * c[3], -gh * c[4], -gh * c[5], -gh * c[6], -gh * c[7])


@jit
def w_solve(fac, r):
    w0, a_vs, ia1, ia2, a_v, w7, a_zs, ia_zr, w1v, w2v, wv1, wv2, wvz, wzv, w_vs_zs, w_zs_vs = fac
    x3, x4, x9, x6 = arrowhead3_solve(ia1, ia2, ia_zr, a_v, w1v, w2v, wzv, wv1, wv2, wvz, r[3], r[4], r[9], r[6])
    x2, x8 = block2_solve(a_vs, w_vs_zs, w_zs_vs, a_zs, r[2], r[8])
    return (r[0] * w0, r[1], x2, x3, x4, r[5], x6, r[7] * w7, x8, x9)


@jit
def project(blk, lane, stride, y):
    return y


@jit
def measured_position(blk, lane, stride, t, s):
    """LVDT reading [m]: the lag state (or the rod position without a lag) plus offset and decalibration."""
    level = level_at(blk, lane, stride, t, FR.decalibration)
    y = s[7] if blk[IX.lvdt_time_constant_s * stride + lane] > 0.0 else s[5]
    return y + blk[IX.lvdt_offset_m * stride + lane] + level * blk[IX.decal_lvdt_offset_m * stride + lane]


@jit
def monitor(blk, lane, stride, t, command_ma, supply_factor, s):
    """(rod position [m], LVDT reading [m], rod velocity [m/s], |p_sec - calibrated I/H map| [Pa], steam-flow
    fraction [-]) for the metrics. The legacy loop is closed mechanically (lever feedback, seed 000 sec. 3):
    the LVDT is instrumentation, so its drift moves what the monitors see and not the valve."""
    return (s[5], measured_position(blk, lane, stride, t, s), s[6],
            abs(s[0] - nominal_secondary_pressure(blk, lane, stride, command_ma)), steam_fraction(blk, lane, stride, s[5]))



@jit
def command_delay(blk, lane, stride):
    return blk[IX.command_delay_s * stride + lane]
