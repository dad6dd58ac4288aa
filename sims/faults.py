"""Fault families: what can fail, the parameters that inject it, and its level in time (the one definition).

A fault of a family has a severity in [0, 1] (0 = healthy, 1 = the worst case the model's mapping rows
describe), an onset time and a ramp (0 = a step at the onset, > 0 = a linear drift to full severity over
the ramp). A family may have options (``jam`` of spool_sticking: the part locks where it is). The
catalogue ``FAMILIES`` names each family's physical mechanism once; a model declares which families it
models and what each does there (its ``fault:<family>`` rows in parameters.csv), and how a severity of 1 maps
onto its physics (its ``group="fault"`` rows). The campaign schema, the sampler, the kernels and the
FMEA all read the families from here.

Compiled part: every model's rhs asks ``fault_level`` (or ``level_at``) for the severity in effect; the
block loop lands a step on each onset and ramp end (``next_fault_event``), so the kink or jump is never
stepped across.
"""
from __future__ import annotations

from collections import namedtuple
from dataclasses import dataclass

from .components._jit import jit
from .parameters import Parameter, Row


@dataclass(frozen=True)
class FaultOption:
    """A yes/no variant of a family, injected as parameter ``fault_<family>_<name>`` (0 or 1)."""
    name: str
    description: str


@dataclass(frozen=True)
class FaultFamily:
    name: str
    mechanism: str               # the physical failure cause (the FMEA's "failure cause" column)
    options: tuple = ()          # FaultOption per option

    def option(self, name: str) -> FaultOption | None:
        return next((o for o in self.options if o.name == name), None)

    def parameters(self, effect: str) -> list[Parameter]:
        """The injection rows of this family in a model where it causes ``effect``."""
        rows = [
            Parameter(f"fault_{self.name}_severity", "1", 0.0, 0.0, 1.0, f"severity of {effect} (0 = healthy, 1 = worst)",
                      "fault injection", "fault"),
            Parameter(f"fault_{self.name}_onset_s", "s", 0.0, 0.0, 1e6, f"time at which {self.name} starts", "fault injection", "fault"),
            Parameter(f"fault_{self.name}_ramp_s", "s", 0.0, 0.0, 1e6, "drift time from onset to full severity (0 = step)",
                      "fault injection", "fault"),
        ]
        return rows

    def option_parameters(self) -> list[Parameter]:
        return [Parameter(f"fault_{self.name}_{o.name}", "1", 0.0, 0.0, 1.0, f"1: {o.description}", "fault injection", "fault")
                for o in self.options]


FAMILIES = {f.name: f for f in (
    FaultFamily("contamination_friction", "particulate or varnish contamination of the oil"),
    FaultFamily("spool_sticking", "silting, varnish or wear debris at the servo spool",
                (FaultOption("jam", "the spool jams where it is at the onset time"),)),
    FaultFamily("spring_loss", "closing-spring fatigue, relaxation or fracture"),
    FaultFamily("leakage", "wear of the piston seal and of the spool lands"),
    FaultFamily("decalibration", "drift of the I/H converter (zero, span) and of the LVDT zero"),
    FaultFamily("trip_dump_failure", "the trip dump valve or its solenoid failing to open, or opening only partly "
                "(stuck poppet, burnt coil, blocked pilot)"),
    FaultFamily("ih_nozzle_fouling", "fouling of the I/H converter's nozzle and orifice by oil contamination: lower "
                "gain, slower response (the commonest contamination failure of LP systems)"),
    FaultFamily("air_entrainment", "air drawn into the oil (suction leak, low tank level, foaming of degraded oil)"),
    FaultFamily("esv_failure", "the emergency stop valve failing to close on a trip or closing slowly (seized or "
                "scaled stem, fouled trip relay, weak closing spring)"),
)}


def fault_parameters(effects: dict[str, str]) -> list[Parameter]:
    """The injection rows of a model's families (``effects``: family -> what it does in this model)."""
    out = []
    for family, effect in effects.items():
        if family not in FAMILIES:
            raise ValueError(f"fault family '{family}' is not in sims.faults.FAMILIES")
        out += FAMILIES[family].parameters(effect)
    for family in effects:  # the option rows after all families' rows (the table order of issue 13)
        out += FAMILIES[family].option_parameters()
    return out


def inverse_ramp_names(effects: dict[str, str]) -> tuple:
    """Derived-row names of the families' inverse ramps, in family order."""
    return tuple(f"inv_ramp_{family}" for family in effects)


def fault_rows(index, effects: dict[str, str], first_inverse_ramp_row: int):
    """Per family (a named tuple, family order): (severity row, onset row, ramp row, inverse-ramp row),
    absolute rows of the block buffer; ``first_inverse_ramp_row`` = N_PARAMS + the derived index of the
    first ``inv_ramp_`` row (they are consecutive)."""
    rows = [(getattr(index, f"fault_{f}_severity"), getattr(index, f"fault_{f}_onset_s"), getattr(index, f"fault_{f}_ramp_s"),
             first_inverse_ramp_row + k) for k, f in enumerate(effects)]
    return namedtuple("FaultRows", list(effects))(*rows)


STEP_INV_RAMP = 1e300  # 1/s: "inverse ramp" of a step fault; (t - onset) x this overflows nowhere below 1e8 s
FIXED_STEP_INV_RAMP = 1e12  # 1/s: a fixed-step kernel's step fault, a 1 ps ramp: off on the onset sample itself


@jit
def inverse_ramp(ramp_s):
    """1 / ramp [1/s]; STEP_INV_RAMP for a step fault (ramp 0)."""
    return 1.0 / ramp_s if ramp_s > 0.0 else STEP_INV_RAMP


@jit
def inverse_ramp_fixed_step(ramp_s):
    """1 / ramp [1/s]; FIXED_STEP_INV_RAMP for a step fault: the convention of the fixed-step camless
    kernel, whose steps do not land on onsets (a step fault takes effect on the sample after its onset)."""
    return 1.0 / ramp_s if ramp_s > 0.0 else FIXED_STEP_INV_RAMP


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
def level_at(blk, lane, stride, t, rows):
    """``fault_level`` of one family (``rows``: its entry of ``fault_rows``) read from the block buffer."""
    return fault_level(t, blk[rows[0] * stride + lane], blk[rows[1] * stride + lane], blk[rows[3] * stride + lane])


@jit
def fill_inverse_ramps(blk, lane, stride, all_rows):
    """Derived rows: each family's inverse ramp (``derive`` of a model calls this once per variant)."""
    for k in range(len(all_rows)):
        blk[all_rows[k][3] * stride + lane] = inverse_ramp(blk[all_rows[k][2] * stride + lane])


@jit
def fault_events(severity, onset_s, ramp_s):
    """The times a fault's level kinks or jumps (its onset and its ramp end) [s]; none (-1) when absent.

    An absent fault (severity 0) adds no event, so a variant without it integrates exactly as if the
    family did not exist (bitwise).
    """
    if severity > 0.0:
        return onset_s, onset_s + ramp_s
    return -1.0, -1.0


@jit
def next_fault_event(blk, lane, stride, all_rows, after, ev):
    """The earliest onset or ramp end of a present fault later than ``after`` and before ``ev`` (else ev)."""
    for k in range(len(all_rows)):
        a, b = fault_events(blk[all_rows[k][0] * stride + lane], blk[all_rows[k][1] * stride + lane],
                            blk[all_rows[k][2] * stride + lane])
        if a > after and a < ev:
            ev = a
        if b > after and b < ev:
            ev = b
    return ev


# --- the rows that map a severity of 1 onto the physics, shared by the models that use them ---------------
CONTAMINATION_FRICTION_FACTOR = Row("contamination_friction_factor", "1", "Coulomb and break-away friction multiplier at severity 1", "fault")
CONTAMINATION_VISCOUS_FACTOR = Row("contamination_viscous_factor", "1", "viscous friction multiplier at severity 1", "fault")
CONTAMINATION_FRICTION_FORCE = Row("contamination_friction_force_n", "N", "Coulomb and break-away friction added at severity 1", "fault")
LEAKAGE_PISTON = Row("leakage_piston_m3_s_pa", "m^3/(s Pa)", "cross-piston leakage coefficient added at severity 1", "fault")
DECALIBRATION_SENSOR_OFFSET = Row("decal_sensor_offset_m", "m", "position sensor offset at severity 1", "fault")
