"""What ``eha`` hands to the shared block loop (sims.core.block_loop): its Jacobian approximation
and block solve, its monitor signals and event times. Physics: ``rhs.py``."""
from ...components._jit import jit
from ...core.ros2 import arrowhead3_solve
from .rhs import FR, OUTPUT_NAMES, IX, N_DERIVED, N_OUTPUTS, N_PARAMS, N_STATES, derive, initial_state, measured_position, numerically_sound, outputs, rhs

# Typical magnitude of each state: the scale of atol and of the reference's atol. The bristle's is the
# presliding displacement's default (friction_presliding_displacement_m).
STATE_SCALE = (1e2, 1e5, 1e5, 1e-2, 1e-2, 1e3, 2e-5)
STROKE_ROW = IX.stroke_m
COMMAND_OUTPUT = OUTPUT_NAMES.index("command_ma")  # the logged (sent) command: before the transport delay
FAULT_ROWS = FR  # the block loop lands steps on each present fault's onset and ramp end (sims.faults)


@jit
def w_factor(gh, j, c):
    """W = I - gh A, A = the Jacobian diagonal plus the (p1, p2, z; v) arrowhead (hub v, spokes p1, p2 and
    the rod bristle z; sims.core.ros2)."""
    return (1.0 / (1.0 - gh * j[0]), 1.0 / (1.0 - gh * j[1]), 1.0 / (1.0 - gh * j[2]), 1.0 - gh * j[4],
            1.0 / (1.0 - gh * j[5]), 1.0 / (1.0 - gh * j[6]),
            -gh * c[0], -gh * c[1], -gh * c[5], -gh * c[2], -gh * c[3], -gh * c[4])


@jit
def w_solve(fac, r):
    w0, ia1, ia2, a_v, w5, ia_z, w1v, w2v, wzv, wv1, wv2, wvz = fac
    x1, x2, x6, x4 = arrowhead3_solve(ia1, ia2, ia_z, a_v, w1v, w2v, wzv, wv1, wv2, wvz, r[1], r[2], r[6], r[4])
    return (r[0] * w0, x1, x2, r[3], x4, r[5] * w5, x6)


@jit
def project(blk, lane, stride, y):
    return y


@jit
def monitor(blk, lane, stride, t, command_ma, supply_factor, s):
    """(rod position [m], sensor reading [m], rod velocity [m/s], 0: the bench has no auxiliary monitor,
    opening fraction y / stroke [-]). The P controller acts on the sensor, so a drifted sensor moves the rod."""
    y = s[3]
    return (y, measured_position(blk, lane, stride, t, y), s[4], 0.0, min(max(y / blk[IX.stroke_m * stride + lane], 0.0), 1.0))



@jit
def command_delay(blk, lane, stride):
    """The transport_delay extension's command delay [s] (0 in the baseline)."""
    return blk[IX.command_delay_s * stride + lane]
