"""What ``sims diagnose --model eha`` fits on the EHA bench: baseline knobs, candidate effects, the data reader,
the split of a single run and the estimation steps from the data (the shared pipeline is ``sims.diagnose``).

    sims diagnose --model eha --data eha_3_3.csv                 # fit on the first move, hold out the second
    sims diagnose --model eha --data eha_3_3.csv --holdout eha_1_4.csv --holdout eha_5_2.csv
    sims diagnose --model eha --data eha_3_3.csv --data eha_5_2.csv   # fit on the first file(s), hold out the last

The strategy is ``forward_selection`` (a black box as the bar, greedy forward selection of the candidates);
the reader is ``data.py`` (offsets, accumulator pressure, load level, controller gains, all from the data).
"""
from __future__ import annotations

import dataclasses

import numpy as np

from ...diagnose.setup import DiagnosisSetup
from ...parameters import InputError
from .data import RAMP_SPEED_M_S, ROD_FORCE_TERMS, Run, controller_from_data, read_run, run_conditions

WARMUP_S = 0.5
MOVE_THRESHOLD_M = 1e-5
# measured column -> model output, and its residual unit: 0.05 mm of position weighs as much as 1 bar of pressure
CHANNELS = {"position_m": "lvdt_position_m", "p1_pa": "p1_pa", "p2_pa": "p2_pa"}
CHANNEL_SCALES = {"position_m": 5e-5, "p1_pa": 1e5, "p2_pa": 1e5}

# Baseline parameters fitted as value = start exp(x), |x| <= bound (log scale: all positive, orders uncertain);
# the start is the parameter table's default (its estimate), the bound how far the data may move it.
BASELINE = {
    "motor_speed_per_cmd_rad_s": 1.0,      # within e^1 of the ramp-flow estimate
    "motor_time_constant_s": 1.5,
    "motor_droop_rad_s_pa": 3.0,
    "pump_internal_leakage_m3_s_pa": 3.0,
    "viscous_friction_n_s_m": 2.0,
    "load_stiffness_n_m": 2.0,
    "bulk_modulus_pa": 1.0,                # 7e7-5e8 Pa: oil with rubber hoses (Watton 2009, ch. 2: hoses cut beta by 2-10x)
    "makeup_conductance_m3_s_pa": 2.0,
}
# Candidate effects: the vocabulary of shared/docs/measured-data.md that this model expresses as kernel
# extensions (all off in the baseline), plus two effects added for a pump-controlled bench with a loading
# circuit (the vocabulary allows additions). effect -> {parameter: (unit, lo, hi, scan values)}: value =
# off + unit x within [lo, hi]; the scan values are tried first (one batched call) and the best starts
# the least-squares fit, because an effect that starts at exactly "off" has a flat cost in some of them.
CANDIDATES = {
    "coulomb_friction": {"friction_coulomb_n": (200.0, 0.0, 4000.0, (100.0, 400.0, 1500.0))},
    "stiction": {"friction_breakaway_n": (300.0, 0.0, 8000.0, (300.0, 1000.0, 3000.0))},
    "spool_deadband": {"motor_deadband_cmd": (50.0, 0.0, 800.0, (30.0, 100.0, 300.0))},
    "internal_leakage": {"piston_leakage_m3_s_pa": (1e-12, 0.0, 5e-11, (3e-13, 2e-12, 1e-11))},
    "transport_delay": {"command_delay_s": (0.01, 0.0, 0.3, (0.01, 0.04, 0.1))},
    "decalibration": {"sensor_offset_m": (1e-4, -2e-3, 2e-3, (-5e-4, -1e-4, 1e-4, 5e-4))},
    "decalibration@position_span": {"sensor_span_error_fraction": (0.005, -0.1, 0.1, (-0.03, -0.01, 0.01, 0.03))},
    "load_circuit_air": {"load_gas_volume_m3": (5e-7, 0.0, 2e-5, (5e-7, 2e-6, 5e-6))},
    "load_circuit_leakage": {"load_leakage_flow_gain": (2e-11, 0.0, 1e-8, (5e-11, 2e-10, 1e-9))},
}
WHAT = {
    "coulomb_friction": "Coulomb friction of the rod seals",
    "stiction": "break-away friction above the sliding level",
    "spool_deadband": "motor/pump dead band (no rotation below a command level): the pump-controlled form of a spool deadband",
    "internal_leakage": "leakage across the piston seal",
    "transport_delay": "dead time between the reference and the controller",
    "decalibration": "position sensor zero offset",
    "decalibration@position_span": "position sensor span error (the reading is (1 + e) times the position; the loop "
                                   "holds the reading, so the rod stops short or overshoots in proportion to the move)",
    "load_circuit_air": "free gas in the loading circuit: the load builds only once the gas is compressed "
                        "(added effect; signature: a soft start, then a stall while the load pressure builds, at each move)",
    "load_circuit_leakage": "leakage of the loading circuit's trapped chamber "
                            "(added effect; signature: the load pressure decays at a hold, the position does not move)",
}
ADDED_EFFECTS = ("load_circuit_air", "load_circuit_leakage")
# Where each candidate acts (the verdict names the site with the effect; a candidate "effect@site" is the
# vocabulary effect at another site, as in st_lp). The pressure sensors have no span candidate: each run's load
# level is estimated from the measured ramp pressures (data.run_conditions), so a span error e scales the
# estimated load by about (1 + e) and the simulated pressures follow it; what is left is e times the pressure
# at rest (about 4.9 bar: 0.15 bar at 3 %, against 1-2 bar of sensor noise). Measured on synth.py's pair with both
# pressure columns scaled by 1.10: the baseline's held-out J is 3.42 against 3.18 without (noise 2.02 and 1.67),
# verdict none (docs/models/eha.md). The position span is declared but, for the same reason, not identifiable on
# this bench's test: the loop holds the reading, so only the rod's true travel changes, which no channel logs.
# Their zeros are set per run by the reader from the rest before the first move. No sensor lag: the position is a
# count read by the controller every cycle, the pressures are logged unfiltered (SOURCE.md).
SITES = {
    "coulomb_friction": "rod seals", "stiction": "rod seals",
    "spool_deadband": "motor and pump (command path)", "internal_leakage": "piston seal",
    "transport_delay": "reference to controller (command path)",
    "decalibration": "position sensor (zero)", "decalibration@position_span": "position sensor (span)",
    "load_circuit_air": "loading circuit", "load_circuit_leakage": "loading circuit's trapped chamber",
}

# Where --discover may write a correction term (sims.diagnose.forward_selection.discover): the rod force balance
# and the chambers' continuity, through the parameter table's discovery-extension rows (0 in the physical
# model; rhs.py adds them). Each term: the feature's symbol, the fit's unit step, the scan values the fit may
# start from (both signs: the shape is what discovery must find), and the nearest vocabulary effect by sign.
# The libraries less two features the baseline already has: v (the viscous friction knob) and a
# laminar cross flow (the named internal_leakage). No sensor site: the position is an encoder count (its gain
# is exact) and the pressure offsets are fitted per run as conditions.
DISCOVERY_SITES = {
    "rod force balance": {
        "equation": "m y'' = p1 A1 - p2 A2 - friction - load + stops + extra rod force (the sgn(v) terms: friction levels "
                    "inside the elasto-plastic law, Fc - e >= 0)",
        "reading": "rod force (+ in extension)",
        "terms": {
            "ext_rod_force_sign_n": {
                "symbol": "sgn(v)", "unit": 200.0, "scan": (-5000.0, -1500.0, -500.0, 500.0, 1500.0),
                "resembles": lambda c: ("coulomb_friction (a constant force against the motion)" if c < 0
                                        else "less friction than the named Coulomb level (no vocabulary effect)")},
            "ext_rod_force_sign_position_n": {
                "symbol": "sgn(v) y/stroke", "unit": 200.0, "scan": (-8000.0, -3000.0, -1000.0, 1000.0, 3000.0),
                "resembles": lambda c: ("friction rising along the stroke (position-dependent friction, not in the "
                                        "vocabulary)" if c < 0 else "less friction along the stroke than the named Coulomb level "
                                        "(not in the vocabulary)")},
            "ext_rod_force_velocity_squared_n_s2_m2": {
                "symbol": "v|v|", "unit": 5e5, "scan": (-2e7, -5e6, -1e6, 1e6, 5e6),
                "resembles": lambda c: ("quadratic damping (not in the vocabulary; nearest: viscous friction)" if c < 0
                                        else "a force growing with speed along the motion (no vocabulary effect)")},
            "ext_rod_force_position_n": {
                "symbol": "y/stroke", "unit": 200.0, "scan": (-5000.0, -1500.0, -500.0, 500.0, 1500.0, 5000.0),
                "resembles": lambda c: ("a spring or a load growing along the stroke (not in the vocabulary)" if c < 0
                                        else "a force pushing out, growing along the stroke (not in the vocabulary)")},
            "ext_rod_force_pressure_m2": {
                "symbol": "(p1 - p2)", "unit": 2e-5, "scan": (-1e-4, -2e-5, 2e-5, 1e-4),
                "resembles": lambda c: ("a pressure-dependent force against extension: seal friction growing with the "
                                        "pressure, or a smaller effective cap area (not in the vocabulary)" if c < 0
                                        else "a larger effective cap area than the table's (not in the vocabulary)")},
            "ext_rod_force_position_squared_n": {
                "symbol": "(y/stroke)^2", "unit": 200.0, "scan": (-5000.0, -1500.0, -500.0, 500.0, 1500.0, 5000.0),
                "resembles": lambda c: ("a load growing faster than linearly along the stroke (not in the vocabulary)"
                                        if c < 0 else "a force pushing out, growing along the stroke (not in the vocabulary)")},
            "ext_rod_force_near_stop_n": {
                "symbol": "(1 - (y - y_stop)/(0.1 stroke))^2 near the retracted stop", "unit": 200.0,
                "scan": (-5000.0, -1500.0, -500.0, 500.0, 1500.0, 5000.0),
                "resembles": lambda c: ("a cushion or seat force near the retracted stop (not in the vocabulary)" if c > 0
                                        else "a force pulling in near the retracted stop (not in the vocabulary)")},
        },
    },
    "chamber continuity": {
        "equation": "V1/beta p1' = q1 - A1 v - extra flow;  V2/beta p2' = q2 + A2 v + extra flow",
        "reading": "flow from chamber 1 to 2",
        "terms": {
            "ext_cross_flow_sqrt_m3_s_pa05": {
                "symbol": "sgn(p1 - p2) sqrt|p1 - p2|", "unit": 1e-10, "scan": (-5e-10, 1e-10, 5e-10, 2e-9),
                "resembles": lambda c: ("internal_leakage through an orifice (turbulent law, where the vocabulary's is "
                                        "laminar)" if c > 0 else "a flow against the pressure difference (no physical reading)")},
            "ext_cross_flow_position_sqrt_m3_s_pa05": {
                "symbol": "(y/stroke) sgn(p1 - p2) sqrt|p1 - p2|", "unit": 1e-10, "scan": (-5e-10, 1e-10, 5e-10, 2e-9),
                "resembles": lambda c: ("internal_leakage that grows along the stroke (a scored bore; not in the "
                                        "vocabulary)" if c > 0 else "a flow against the pressure difference (no physical reading)")},
        },
    },
}


def read(path: str, _spec) -> Run:
    return read_run(path)


def moves(run: Run) -> list[tuple[float, float]]:
    """(start, end) times of each excursion of the reference away from its initial value."""
    away = np.abs(run.reference_m - run.reference_m[0]) > MOVE_THRESHOLD_M
    edges = np.flatnonzero(np.diff(away.astype(int)))
    starts = [run.time_s[i + 1] for i in edges if not away[i]]
    ends = [run.time_s[i + 1] for i in edges if away[i]]
    if away[0]:
        starts = [run.time_s[0]] + starts
    if away[-1]:
        ends = ends + [run.time_s[-1]]
    return list(zip(starts, ends))


def time_split(run: Run, path: str) -> float:
    """Where a lone run is split: midway between the end of the first move and the start of the second."""
    m = moves(run)
    if len(m) < 2:
        raise InputError(f"{path}: column 'reference_m': one move only; a single file needs two moves (fit on the first, "
                         "hold out the second) - or give a second file to hold out")
    return 0.5 * (m[0][1] + m[1][0])


def segments(run: Run) -> dict:
    """Masks of the test's segments from the reference (the signature of an effect shows in one of them)."""
    rate = run.reference_rate()
    ext = rate > RAMP_SPEED_M_S
    ret = rate < -RAMP_SPEED_M_S
    moving = np.abs(rate) > RAMP_SPEED_M_S
    high = run.reference_m > run.reference_m[0] + MOVE_THRESHOLD_M
    return {"extension ramp": ext, "retraction ramp": ret, "hold (extended)": high & ~moving,
            "rest (retracted)": ~high & ~moving}


def estimate_controller(runs: list[Run], windows: list[np.ndarray]) -> dict:
    """Controller gains identified on the fitted samples only (``data.controller_from_data``)."""
    if not any(np.isfinite(r.motor_cmd[w]).any() for r, w in zip(runs, windows)):
        return {}  # no motor_cmd column: the parameter table's controller defaults
    clipped = [dataclasses.replace(r, reference_m=r.reference_m[w], position_m=r.position_m[w], motor_cmd=r.motor_cmd[w])
               for r, w in zip(runs, windows)]
    return controller_from_data(clipped)


def conditions(run: Run, spec, values: dict, window: np.ndarray | None) -> dict:
    """The run's offsets, accumulator pressure and load level, with the viscous friction of ``values`` and the
    rod force of its discovery terms taken out of the load (``data.run_conditions``): a discovered term is
    fitted jointly with the load level it implies."""
    table = spec.table.by_name
    viscous = values.get("viscous_friction_n_s_m", table["viscous_friction_n_s_m"].default)
    terms = {n: values[n] for n in ROD_FORCE_TERMS if values.get(n, 0.0) != 0.0}
    return run_conditions(run, viscous, window, terms, values.get("cylinder_stroke_m", table["cylinder_stroke_m"].default),
                          values.get("stop_low_m", table["stop_low_m"].default),
                          values.get("friction_coulomb_n", table["friction_coulomb_n"].default))


def synthesise(argv) -> int:
    """``python -m sims.diagnose.synth --model eha ...``: the bench's synthetic runs (synth.py)."""
    from .synth import main
    return main(argv)


SETUP = DiagnosisSetup(
    strategy="forward_selection",
    baseline=BASELINE,
    candidates=CANDIDATES,
    read=read,
    split_single=time_split,
    split_single_says="fitted on the first move, held out the second",
    warmup_s=WARMUP_S,
    channels=CHANNELS,
    channel_scales=CHANNEL_SCALES,
    effect_meanings=WHAT,
    takes_holdout=True,
    estimate=estimate_controller,
    conditions=conditions,
    segments=segments,
    synthesise=synthesise,
    sites=SITES,
    discovery_sites=DISCOVERY_SITES,
    # Five starts, as eha_calibration: from one start the result on the shared runs was the least-squares solver's
    # path (eha_1_4's held-out gain 26.9 % at rtol 5e-6 and 22.2 % at 5e-7, the fitted cost the same to 1e-5;
    # docs/models/eha.md). eha_calibration's default --starts too.
    fit_starts=5,
)
