"""``st_lp``: legacy LP oil actuator of a steam-turbine control valve (seed 000).

Command 4-20 mA -> I/H converter -> secondary pressure -> servo spool (seed
000 eq. 1) with lever feedback -> 4-way valve on primary oil -> double-acting
cylinder (eq. 3) -> lever (eq. 2) -> fail-safe spring, valve guide, shutters.
"""
from ..registry import declare_model
from .diagnosis import SETUP as DIAGNOSIS

MODEL = declare_model(
    __name__,
    description="steam-turbine control valve, legacy LP oil actuator (seed 000)",
    default_dt_s=5e-4,  # the seed rig's 2 kHz sampling; ramps 0.005 %, trip 0.10 % of stroke vs Radau
    diagnosis=DIAGNOSIS,
    # Friction that sticks (issue 16) needs a tighter default than sims.core.solver's 5e-6: measured against
    # Radau at 1e-11, the review's stuck-spool steps are 0.133 % (severity 0.25) and 0.041 % (0.5) of stroke
    # off at 5e-6, 0.057 % and 0.011 % at 1e-6, for 1.7x the steps (docs/core.md, "Accuracy").
    default_tolerance=1e-6,
)
