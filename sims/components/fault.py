"""Fault families as time-dependent parameter changes: the one definition of a fault's level in time.

A fault of a family has a severity in [0, 1], an onset time and a ramp (0 = a step at the onset,
> 0 = a linear drift to full severity over the ramp). Every model's rhs asks ``fault_level`` for
the severity in effect; the block loop lands a step on each onset and ramp end
(sims.core.block_loop), so the kink or jump is never stepped across.
"""
from ._jit import jit


STEP_INV_RAMP = 1e300  # 1/s: "inverse ramp" of a step fault; (t - onset) x this overflows nowhere below 1e8 s


@jit
def inverse_ramp(ramp_s):
    """1 / ramp [1/s]; STEP_INV_RAMP for a step fault (ramp 0)."""
    return 1.0 / ramp_s if ramp_s > 0.0 else STEP_INV_RAMP


@jit
def fault_level(t, severity, onset_s, inv_ramp):
    """Severity in effect at time t [-]: 0 before the onset, rising linearly over the ramp to ``severity``.

    A step fault (inv_ramp = STEP_INV_RAMP) is on from its onset inclusive (right-continuous: the step
    that starts at the onset sees it, the one ending there does not; sims.core.stepping): the added
    ``is_step`` makes the level 1 at t = onset and leaves it 0 one ulp before. Written without a branch
    (min/max only), like everything the SIMD lane loop inlines.
    """
    is_step = min(max(inv_ramp - 0.5 * STEP_INV_RAMP, 0.0), 1.0)  # 1 for a step fault, 0 for a ramp
    return severity * min(max((t - onset_s) * inv_ramp + is_step, 0.0), 1.0)


@jit
def fault_events(severity, onset_s, ramp_s):
    """The times a fault's level kinks or jumps (its onset and its ramp end) [s]; none (-1) when absent.

    The block loop lands a step on each (sims.core.block_loop). An absent fault (severity 0) adds no
    event, so a variant without it integrates exactly as if the family did not exist (bitwise).
    """
    if severity > 0.0:
        return onset_s, onset_s + ramp_s
    return -1.0, -1.0
