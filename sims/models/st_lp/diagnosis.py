"""What ``sims diagnose`` may fit on ``st_lp``: the calibrated baseline knobs, the candidate effects, the data and
the synthetic tests (the shared pipeline is ``sims.diagnose``; this is the model's part of it).

Baseline knobs are design values known to a few percent: each carries a Gaussian prior (``prior_rel``,
relative standard deviation around the parameter table's default, or a sidecar's ``known`` value) that
enters the least-squares problem as one extra residual row, so the calibration can move them only as far
as the data insists. An effect frees its own parameters (prior removed) within the parameter table's
range, starting from "off". ``scale`` is the magnitude the optimiser sees as one unit; ``ties`` keep a
dependent parameter at a fixed distance from a fitted one.
"""
from __future__ import annotations

from ...diagnose import data as command_tests
from ...diagnose.setup import DiagnosisSetup

# name -> relative prior sd (the nominal value is the parameter table's default)
BASELINE = {
    "guide_mass_kg": {"prior_rel": 0.10},
    "cylinder_damping_n_s_m": {"prior_rel": 0.10},
    "spool_port_width_m": {"prior_rel": 0.05},
    "supply_pressure_pa": {"prior_rel": 0.03},
    "closing_spring_rate_n_m": {"prior_rel": 0.05},
}

# effect -> {parameter: {start, lo, hi, scale}}; lo/hi inside the parameter table's range.
CANDIDATES = {
    "coulomb_friction": {"friction_coulomb_rod_n": dict(start=150.0, lo=0.0, hi=2e4, scale=300.0)},
    "coulomb_friction@spool": {"friction_coulomb_spool_n": dict(start=1.0, lo=0.0, hi=500.0, scale=2.0)},
    "stiction": {"friction_breakaway_rod_n": dict(start=150.0, lo=150.0, hi=4e4, scale=300.0)},
    # break-away above sliding friction on the servo spool (its Coulomb level stays at the design 1 N)
    "stiction@spool": {"friction_breakaway_spool_n": dict(start=1.0, lo=1.0, hi=1000.0, scale=2.0)},
    "spool_deadband": {"spool_overlap_m": dict(start=0.0, lo=0.0, hi=2e-3, scale=1e-4)},
    "internal_leakage": {"piston_leakage_m3_s_pa": dict(start=0.0, lo=0.0, hi=1e-8, scale=2e-11)},
    "internal_leakage@spool": {"spool_clearance_conductance_m3_s_pa": dict(start=4e-12, lo=0.0, hi=1e-9, scale=1e-11)},
    "decalibration": {"ih_zero_offset_pa": dict(start=0.0, lo=-1e5, hi=1e5, scale=5e3),
                      "ih_span_factor": dict(start=1.0, lo=0.5, hi=1.5, scale=0.05),
                      "lvdt_offset_m": dict(start=0.0, lo=-0.01, hi=0.01, scale=5e-4)},
    # the LVDT alone out of calibration: its zero and its span (measured = span x position + offset)
    "decalibration@lvdt": {"lvdt_offset_m": dict(start=0.0, lo=-0.01, hi=0.01, scale=5e-4),
                           "lvdt_span_factor": dict(start=1.0, lo=0.5, hi=1.5, scale=0.01)},
    "sensor_lag": {"lvdt_time_constant_s": dict(start=0.0, lo=0.0, hi=0.5, scale=0.01)},
    # a first-order lag of the other signal path, the command's: the I/H converter slower than designed
    "sensor_lag@ih_converter": {"ih_time_constant_s": dict(start=0.02, lo=0.002, hi=0.5, scale=0.01)},
    "transport_delay": {"command_delay_s": dict(start=0.0, lo=0.0, hi=0.5, scale=0.02)},
    "supply_pressure_drop": {"supply_drop_fraction": dict(start=0.0, lo=0.0, hi=0.9, scale=0.1),
                             "supply_line_resistance_pa_s_m3": dict(start=0.0, lo=0.0, hi=1e10, scale=1e8)},
    "steam_force": {"steam_force_closed_n": dict(start=0.0, lo=-2e4, hi=2e4, scale=1000.0)},
    "spring_loss": {"closing_spring_rate_n_m": dict(start=5.0e4, lo=0.0, hi=1e6, scale=1e4),
                    "closing_spring_preload_n": dict(start=2500.0, lo=0.0, hi=5e4, scale=500.0)},
    "air_entrainment": {"bulk_modulus_factor": dict(start=1.0, lo=0.05, hi=1.0, scale=0.1)},
}
# coulomb_friction raises sliding and break-away friction together (the stiction margin stays).
TIES = {"coulomb_friction": {"friction_breakaway_rod_n": ("friction_coulomb_rod_n", 0.0)},
        "coulomb_friction@spool": {"friction_breakaway_spool_n": ("friction_coulomb_spool_n", 0.0)}}

# Where each candidate acts (the verdict names the site with the effect). A candidate "effect@site" is the
# same vocabulary effect at another site of this model.
SITES = {
    "coulomb_friction": "rod packing", "coulomb_friction@spool": "servo spool", "stiction": "rod packing",
    "stiction@spool": "servo spool", "decalibration@lvdt": "LVDT (offset, span)",
    "spool_deadband": "servo spool metering edges", "internal_leakage": "piston seal",
    "internal_leakage@spool": "servo spool clearance", "decalibration": "I/H converter (zero, span) and LVDT (offset)",
    "sensor_lag": "LVDT (position measurement)", "sensor_lag@ih_converter": "I/H converter (command path)",
    "transport_delay": "command path", "supply_pressure_drop": "primary oil supply",
    "steam_force": "valve guide", "spring_loss": "closing spring", "air_entrainment": "cylinder oil",
}

# Where --discover may write a correction term (sims.diagnose.discover). Sensor output equations: the correction
# is added to the simulated output. Balances (kind "balance"): the correction is an extension parameter of
# parameters.csv per (site, feature), added inside rhs.py's equation (0 in the physical model); "scale" is
# the coefficient's unit step for the finite-difference sensitivities (about what moves the fit by a
# noise sd or more on this rig).


def _rod_resembles(signs: dict) -> str:
    if signs.get("sgn(v) y/stroke") and signs.get("sgn(v) y/stroke", 0) < 0:
        return "position-dependent friction on the rod (coulomb_friction rising with lift; not in the vocabulary)"
    if signs.get("v|v|", 0) < 0:
        return "quadratic (turbulent) damping of the rod (not in the vocabulary; the nearest is coulomb_friction + viscous damping)"
    if signs.get("sgn(v)", 0) < 0:
        return "coulomb_friction at the rod packing"
    if signs.get("v", 0) < 0:
        return "more viscous damping of the rod (cylinder_damping_n_s_m; not a vocabulary effect)"
    if "y/stroke" in signs or "(y/stroke)^2" in signs:
        return "a lift-dependent load on the rod (steam_force or spring_loss when it grows with lift)"
    if "near closed stop" in signs:
        return "a force near the seat (a cushion or seat effect; not in the vocabulary)"
    if "p1 - p2" in signs:
        return "a pressure-area error of the piston (not in the vocabulary)"
    return "a force on the rod the vocabulary has no word for"


def _spool_resembles(signs: dict) -> str:
    if signs.get("sgn(v_s)", 0) < 0:
        return "coulomb_friction at the servo spool"
    if "x_s" in signs:
        return "a changed spool centring stiffness (spool_spring_rate_n_m, or a flow force)"
    return "a force on the servo spool the vocabulary has no word for"


def _chamber_resembles(signs: dict) -> str:
    if any(v < 0 for v in signs.values()):
        kind = "pressure-dependent (orifice-like) " if any("sqrt" in f for f in signs) else ""
        return f"internal_leakage: a {kind}leak out of the chamber (the vocabulary's is linear, across the piston seal)"
    return "an extra inflow into the chamber (a flow the vocabulary has no word for)"


_ROD = "extension parameters of the rod force balance"
BALANCE_SITES = {
    "rod force balance": {
        "kind": "balance", "reading": "rod force", "channel": "position_m", "resembles": _rod_resembles,
        "equation": "seed 000 eq. 3: M y'' = p1 A1 - p2 A2 - sigma y' - F_load - F_r + extra rod force (on the rod, + opening)",
        "features": {
            # the two sgn(v) terms are friction levels inside the rod's elasto-plastic law (rhs.discovered_friction_levels):
            # they stick and slip as the packing's own friction, with no smoothing of sgn(v) at v = 0
            "sgn(v)": {"parameter": "extra_rod_force_sgn_v_n", "scale": 50.0, "symbol": "sgn(v)",
                       "meaning": "a Coulomb friction (both levels of the rod's elasto-plastic law)"},
            "sgn(v) y/stroke": {"parameter": "extra_rod_force_sgn_v_x_n", "scale": 50.0, "symbol": "sgn(v) y/stroke",
                                "meaning": "a friction that grows with position (both levels of the rod's elasto-plastic law)"},
            "v": {"parameter": "extra_rod_force_v_n_s_m", "scale": 200.0, "symbol": "v", "meaning": "a viscous force"},
            "v|v|": {"parameter": "extra_rod_force_v_abs_v_n_s2_m2", "scale": 1.0e4, "symbol": "v|v|",
                     "meaning": "a quadratic (turbulent) damping"},
            "y/stroke": {"parameter": "extra_rod_force_x_n", "scale": 50.0, "symbol": "y/stroke", "meaning": "a position-proportional load"},
            "(y/stroke)^2": {"parameter": "extra_rod_force_x2_n", "scale": 50.0, "symbol": "(y/stroke)^2", "meaning": "a quadratic load"},
            "p1 - p2": {"parameter": "extra_rod_force_dp_m2", "scale": 1.0e-4, "symbol": "(p1 - p2)", "meaning": "a pressure-area error"},
            "near closed stop": {"parameter": "extra_rod_force_near_stop_n", "scale": 50.0, "symbol": "(1 - y/(0.1 stroke))^2 [y < 0.1 stroke]",
                                 "meaning": "a force near the seat"},
        }},
    "spool force balance": {
        "kind": "balance", "reading": "spool force", "channel": "position_m", "resembles": _spool_resembles,
        "equation": "seed 000 eq. 1: M x_s'' = P_sec A - K (x_s + x0 + r y) - F_friction + F_flow + extra spool force (+ opening)",
        "features": {
            "sgn(v_s)": {"parameter": "extra_spool_force_sgn_v_n", "scale": 1.0, "symbol": "sgn(v_s)",
                         "meaning": "a Coulomb friction (both levels of the spool's elasto-plastic law)"},
            "v_s": {"parameter": "extra_spool_force_v_n_s_m", "scale": 50.0, "symbol": "v_s", "meaning": "a viscous force"},
            "x_s": {"parameter": "extra_spool_force_x_n_m", "scale": 2000.0, "symbol": "x_s", "meaning": "a spring force"},
        }},
    "piston (both chamber continuities)": {
        "kind": "balance", "reading": "flow across the piston", "channel": "position_m", "resembles": _chamber_resembles,
        "equation": "Merritt eq. 2-37 of both chambers: a flow q_x out of the cap chamber's continuity and into the rod chamber's "
                    "(extra inflows theta phi(p1 - p2) and theta phi(p2 - p1): theta < 0 is a leak from the higher pressure)",
        "features": {
            "p1 - p2": {"parameter": ("extra_cap_flow_dp_m3_s_pa", "extra_rod_flow_dp_m3_s_pa"), "scale": 2.0e-11,
                        "symbol": "(p1 - p2)", "meaning": "a laminar leak across the piston"},
            "sqrt|p1 - p2|": {"parameter": ("extra_cap_flow_sqrt_dp_m3_s_pa05", "extra_rod_flow_sqrt_dp_m3_s_pa05"), "scale": 1.0e-8,
                              "symbol": "sgn(p1 - p2) sqrt|p1 - p2|", "meaning": "an orifice-like leak across the piston"},
            "y sqrt|p1 - p2|": {"parameter": ("extra_cap_flow_x_sqrt_dp_m3_s_pa05", "extra_rod_flow_x_sqrt_dp_m3_s_pa05"),
                                "scale": 2.0e-8, "symbol": "(y/stroke) sgn(p1 - p2) sqrt|p1 - p2|",
                                "meaning": "a position-dependent orifice-like leak across the piston"},
        }},
    "cap chamber continuity": {
        "kind": "balance", "reading": "cap-chamber inflow", "channel": "position_m", "resembles": _chamber_resembles,
        "equation": "Merritt eq. 2-37: V1/beta p1' = q_A - q_dump - C (p1 - p2) - A1 y' + extra cap-chamber inflow",
        "features": {
            "p1 - p2": {"parameter": "extra_cap_flow_dp_m3_s_pa", "scale": 2.0e-11, "symbol": "(p1 - p2)", "meaning": "a laminar leak"},
            "sqrt|p1 - p2|": {"parameter": "extra_cap_flow_sqrt_dp_m3_s_pa05", "scale": 1.0e-8, "symbol": "sgn(p1 - p2) sqrt|p1 - p2|",
                              "meaning": "an orifice-like leak"},
            "y sqrt|p1 - p2|": {"parameter": "extra_cap_flow_x_sqrt_dp_m3_s_pa05", "scale": 2.0e-8,
                                "symbol": "(y/stroke) sgn(p1 - p2) sqrt|p1 - p2|", "meaning": "a position-dependent orifice-like leak"},
        }},
    "rod chamber continuity": {
        "kind": "balance", "reading": "rod-chamber inflow", "channel": "position_m", "resembles": _chamber_resembles,
        "equation": "Merritt eq. 2-37: V2/beta p2' = q_B + C (p1 - p2) + A2 y' + extra rod-chamber inflow",
        "features": {
            "p2 - p1": {"parameter": "extra_rod_flow_dp_m3_s_pa", "scale": 2.0e-11, "symbol": "(p2 - p1)", "meaning": "a laminar leak"},
            "sqrt|p2 - p1|": {"parameter": "extra_rod_flow_sqrt_dp_m3_s_pa05", "scale": 1.0e-8, "symbol": "sgn(p2 - p1) sqrt|p2 - p1|",
                              "meaning": "an orifice-like leak"},
            "y sqrt|p2 - p1|": {"parameter": "extra_rod_flow_x_sqrt_dp_m3_s_pa05", "scale": 2.0e-8,
                                "symbol": "(y/stroke) sgn(p2 - p1) sqrt|p2 - p1|", "meaning": "a position-dependent orifice-like leak"},
        }},
}

def _linkage_resembles(signs: dict) -> str:
    if signs.get("offset", 0) < 0:
        return ("the lever sits lower on the rod than rigged: a play in the rod-lever pin held shut by the linkage's "
                "load (backlash, b = -2 x offset), or a rigging error (not in the vocabulary)")
    return "the lever sits higher on the rod than rigged: a rigging error of the linkage (not in the vocabulary)"


BALANCE_SITES["lever kinematics"] = {
    "kind": "balance", "reading": "rod-pin offset", "channel": "force_n", "resembles": _linkage_resembles,
    "equation": "seed 000 eq. 2: lift = (y + offset) b / a, the rod-pin position the lever follows (spring, steam and "
                "shutters see the lift)",
    "features": {
        "offset": {"parameter": "extra_linkage_offset_m", "scale": 1.0e-4, "symbol": "(constant)",
                   "meaning": "an offset of the rod pin the lever follows (a play held shut, a rigging error)"},
    }}

SENSOR_SITES = {
    "LVDT output": {"channel": "position_m", "state": "position_m", "symbol": "y", "channel_unit": "m", "state_unit": "m",
                    "sensor": "LVDT", "reading": "LVDT reading",
                    "equation": "measured position = span x rod position y (through the LVDT's lag) + offset + correction",
                    "features": ["offset", "gain", "rate", "square", "cube"], "offset_parameter": "lvdt_offset_m",
                    "gain_parameter": "lvdt_span_factor"},
    "load pin output": {"channel": "force_n", "state": "force_n", "symbol": "F", "channel_unit": "N", "state_unit": "N",
                        "sensor": "load pin", "reading": "load-pin reading",
                        "equation": "measured force = rod force F + correction",
                        "features": ["offset", "gain", "rate", "square"]},
}
DISCOVERY_SITES = {**BALANCE_SITES, **SENSOR_SITES}

# measured-data column -> model output
CHANNELS = {"position_m": "lvdt_position_m", "force_n": "force_n", "p_sec_pa": "p_sec_pa",
            "p_supply_pa": "p_supply_pa", "p1_pa": "p1_pa", "p2_pa": "p2_pa"}


def test_points() -> list[tuple[float, float]]:
    """The short ramps-and-holds test (time s, command fraction): fit part to 4.8 s, held-out after."""
    return [(0.0, 0.2), (0.6, 0.2), (2.0, 0.8), (2.8, 0.8), (4.0, 0.3), (4.8, 0.3), (5.6, 0.7), (6.4, 0.7),
            (6.4, 0.4), (7.2, 0.4), (7.8, 0.6), (8.4, 0.6)]


# The synthetic rig of ``python -m sims.diagnose.synth`` (seed 000 sec. 4: LVDT, load pin, pressure on
# primary and secondary oil, 2 kHz).
SYNTHETIC_TEST = {
    "sample_rate_hz": 2000.0,
    # column: (noise standard deviation, quantisation step), SI units.
    "sensors": {
        "position_m": (2e-6, 1e-6),        # LVDT: 0.004 % of 50 mm noise, 16-bit over 65 mm
        "force_n": (5.0, 0.6),             # load pin: 16-bit over +-20 kN
        "p_sec_pa": (300.0, 15.0),         # secondary oil, 0-10 bar transmitter
        "p_supply_pa": (500.0, 30.0),      # primary oil, 0-20 bar transmitter
    },
    "command_noise_ma": (0.0005, 0.0005),  # the recorded command: the sequencer's digital set point, 16-bit (0.003 % of span)
    # Range of each effect, from the smallest this rig detects to a large fault: parameter -> (low, high),
    # drawn uniformly, or log-uniformly for the parameters in "log_uniform" (a sign is drawn where stated).
    # Before issue 20 the ranges stopped a few times above the detectable floor (leakage 8e-11, lag 50 ms).
    "effect_ranges": {
        "coulomb_friction": {"friction_coulomb_rod_n": (600.0, 3000.0)},
        "coulomb_friction@spool": {"friction_coulomb_spool_n": (3.0, 8.0)},
        "stiction": {"friction_breakaway_rod_n": (1200.0, 2200.0)},  # above ~2500 N the rod stick-slips (docs/diagnose)
        "stiction@spool": {"friction_breakaway_spool_n": (4.0, 12.0)},
        "decalibration@lvdt": {"lvdt_offset_m": (-1e-3, 1e-3), "lvdt_span_factor": (1.02, 1.06)},
        "spool_deadband": {"spool_overlap_m": (1.0e-4, 6.0e-4)},
        "internal_leakage": {"piston_leakage_m3_s_pa": (2.0e-11, 1.5e-9)},
        "internal_leakage@spool": {"spool_clearance_conductance_m3_s_pa": (4.0e-11, 5.0e-10)},
        "decalibration": {"ih_zero_offset_pa": (0.05e5, 0.15e5), "ih_span_factor": (0.9, 1.1), "lvdt_offset_m": (-1e-3, 1e-3)},
        "sensor_lag": {"lvdt_time_constant_s": (0.01, 0.2)},
        "sensor_lag@ih_converter": {"ih_time_constant_s": (0.06, 0.3)},
        "transport_delay": {"command_delay_s": (0.02, 0.3)},
        "supply_pressure_drop": {"supply_drop_fraction": (0.2, 0.4)},
        "steam_force": {"steam_force_closed_n": (1500.0, 8000.0)},
        "spring_loss": {"closing_spring_rate_n_m": (0.5e4, 3.0e4), "closing_spring_preload_n": (800.0, 2000.0)},
        "air_entrainment": {"bulk_modulus_factor": (0.05, 0.07)},
    },
    # Effects outside the vocabulary (python -m sims.diagnose.synth --effect NAME; tests/test_diagnose.py): no
    # candidate has them; discovery should write them out in the right equation. Made with the discovery
    # extension parameters of parameters.csv (the physics each stands for in docs/diagnosis.md).
    "out_of_vocabulary": {
        # quadratic (turbulent) damping of the rod: F = -c v|v|, c in N s^2/m^2
        "quadratic_damping": {"extra_rod_force_v_abs_v_n_s2_m2": (-4.0e5, -2.0e5)},
        # rod friction that grows with lift (a packing worn unevenly, a bent rod): F = -F1 sgn(v) y/stroke
        "position_dependent_friction": {"extra_rod_force_sgn_v_x_n": (-2500.0, -1500.0)},
        # an orifice-like leak across the piston (a scored seal: q = k sgn(dp) sqrt|dp|, the conductance falls
        # with pressure), the same flow out of the cap chamber and into the rod chamber
        "pressure_dependent_leakage": {"extra_cap_flow_sqrt_dp_m3_s_pa05": (-5.0e-8, -2.5e-8)},
        # play of total width b in the rod-lever pin joint (worn pin and bore), held shut by the linkage's load:
        # the lever follows the rod at y - b/2 (sims.components.lever.backlash_driven_position), b in m. From
        # 0.5 mm: at 0.24 mm (a 4 N lighter load at the pin, 0.8 load-pin noise sd) the calibration absorbs it
        # as a 0.5 kg lighter guide and the discovered term pays 19 held-out score points, below the 50 kept
        # (measured, seed 64; docs/diagnosis.md)
        "backlash": {"lever_backlash_m": (5.0e-4, 2.0e-3)},
    },
    # the out-of-vocabulary effects' dependent parameters: name -> {dependent: (drawn parameter, factor)}
    "out_of_vocabulary_ties": {"pressure_dependent_leakage": {"extra_rod_flow_sqrt_dp_m3_s_pa05": ("extra_cap_flow_sqrt_dp_m3_s_pa05", 1.0)}},
    "signed": {"ih_zero_offset_pa", "steam_force_closed_n"},
    "log_uniform": {"lever_backlash_m", "friction_coulomb_rod_n", "spool_overlap_m", "piston_leakage_m3_s_pa", "spool_clearance_conductance_m3_s_pa",
                    "lvdt_time_constant_s", "ih_time_constant_s", "command_delay_s", "steam_force_closed_n"},
    "baseline_spread": 0.03,  # baseline parameters drawn uniformly within +-3 % of their design value
    "test_points": test_points,
}

SETUP = DiagnosisSetup(
    strategy="bic_scan",
    baseline=BASELINE,
    candidates=CANDIDATES,
    ties=TIES,
    read=command_tests.read_command_test,
    split_single=command_tests.split_last_fraction,
    warmup_s=command_tests.WARMUP_S,
    channels=CHANNELS,
    segments=command_tests.segment_labels,
    default_for_unlabelled=True,  # `sims diagnose` took st_lp before it served other models
    synthetic_test=SYNTHETIC_TEST,
    sites=SITES,
    discovery_sites=DISCOVERY_SITES,
    # a break-away above the sliding friction makes the part stick-slip: the slip's instant moves by milliseconds
    # with the break-away (a needle in the trajectory cost, docs/diagnosis.md), so these are judged on the slow cost
    stick_slip=("stiction", "stiction@spool"),
    # discovery after `none` too: a play in the lever linkage is absorbed by the calibration as a lighter guide
    # (white residuals) and only a discovered rod-pin offset shows it; on clean data discovery keeps nothing
    # (measured 5 of 5 clean cases, the best held-out score gain -6 against the margin 50; docs/diagnosis.md)
    discover_after=("none", "unexplained"),
)
