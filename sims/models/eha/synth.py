"""Synthetic EHA runs with a hidden effect: the check that ``sims diagnose --model eha`` finds what is there.

``python -m sims.models.eha.synth --effect load_circuit_leakage --load 6000 --seed 1 --out run.csv``
(or ``python -m sims.diagnose.synth --model eha ...``: the generator the model's diagnosis setup declares)

The reference is the shared runs' pattern (a 37.5 mm move with a 4 s hold, a rest, an 18.75 mm move,
12.5 mm/s ramps, 31 s at 1 kHz). The "truth" is the model with baseline parameters away from the
parameter table's defaults (the fit does not start at the answer) and, optionally, one candidate
effect switched on. The recorded columns carry what the reader must undo on the real bench: a
rod-side pressure sensor offset, the sensors' noise (measured on the shared runs' rest windows:
p1 about 1 bar, p2 about 2 bar RMS) and the 0.025 mm position quantisation. The truth goes to
``<out>.truth.json``, which the diagnosis never reads.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import pandas as pd

from ...core.solver import Solver
from ...simulate import metric_settings, run_kernel
from .data import reference_profile
from .rhs import TABLE

SAMPLE_DT_S = 1e-3
# The truth is integrated under error control 500x tighter than the diagnosis's default (eha: 5e-6): the data
# must not share the diagnosis's integration error (and a fixed step does not resolve a rod that sticks).
TRUTH_SOLVER = Solver(rtol=1e-8, atol=1e-8)
DURATION_S = 31.0
RAMP_SPEED_M_S = 0.0125
POSITION_STEP_M = 2.5e-5          # the bench's position count
NOISE_PA = {"p1_pa": 1.0e5, "p2_pa": 2.0e5}
P2_SENSOR_OFFSET_PA = -0.6e5

# Truth baseline: within the fit's ranges, away from the table defaults.
TRUTH_BASELINE = {"motor_speed_per_cmd_rad_s": 0.105, "motor_time_constant_s": 0.08, "motor_droop_rad_s_pa": 2e-8,
                  "pump_internal_leakage_m3_s_pa": 8e-13, "viscous_friction_n_s_m": 5e4, "load_stiffness_n_m": 5e6,
                  "bulk_modulus_pa": 1.5e8, "makeup_conductance_m3_s_pa": 3e-11,
                  "controller_gain_cmd_m": 3.74e5, "controller_retract_gain_ratio": 0.74, "controller_saturation_cmd": 1256.0}
# Hidden effect magnitudes: about what the shared runs give for them (README "EHA").
EFFECTS = {"load_circuit_leakage": {"load_leakage_flow_gain": 3e-10},
           "load_circuit_air": {"load_gas_volume_m3": 3e-6},
           "spool_deadband": {"motor_deadband_cmd": 150.0},
           # a 3 % span error of the position count (the top of the candidate's scan). Not found, and cannot be: the
           # loop holds the reading, the load is estimated from the pressures, so no logged channel moves beyond
           # its noise (held-out J of the baseline 3.11 at 3 % and at 10 %, 3.18 without; docs/models/eha.md)
           "decalibration@position_span": {"sensor_span_error_fraction": 0.03},
           "none": {},
           # outside the vocabulary (for --discover): friction growing along the stroke, 0 at the retracted
           # end and 3 kN at mid-stroke, written through the discovery-extension row of the same shape, so it
           # checks that discovery picks the right equation, feature and sign, not a shape outside its library
           "position_friction": {"ext_rod_force_sign_position_n": -6000.0}}
OUT_OF_VOCABULARY = ("position_friction",)


def reference() -> tuple[np.ndarray, np.ndarray]:
    """(time [s], reference [m]) at 1 kHz: the shared runs' pattern."""
    big, small = 0.0375, 0.01875
    pts = [(0.0, 0.0), (3.5, 0.0), (3.5 + big / RAMP_SPEED_M_S, big), (10.5, big), (10.5 + big / RAMP_SPEED_M_S, 0.0),
           (16.5, 0.0), (16.5 + small / RAMP_SPEED_M_S, small), (20.0, small), (20.0 + small / RAMP_SPEED_M_S, 0.0), (DURATION_S, 0.0)]
    t = np.arange(0.0, DURATION_S + 1e-9, SAMPLE_DT_S)
    r = np.interp(t, [p[0] for p in pts], [p[1] for p in pts])
    return t, r


def make_run(out: Path, effect: str = "none", extend_load_n: float = 6000.0, retract_load_n: float = 2000.0, seed: int = 0) -> dict:
    """Simulate the truth on the reference, add the bench's sensor errors, write ``out`` (CSV) and its truth."""
    if effect not in EFFECTS:
        raise ValueError(f"effect must be one of {', '.join(EFFECTS)}")
    t, ref = reference()
    prof = reference_profile("synthetic", t, ref)
    truth = {**TRUTH_BASELINE, **EFFECTS[effect], "load_extend_force_n": extend_load_n, "load_retract_force_n": retract_load_n}
    P = TABLE.build(1, truth)
    _m, status, _c, tr, _st = run_kernel("eha", np.ascontiguousarray(P), prof, TRUTH_SOLVER, metric_settings(prof, model="eha"),
                                         (0,), SAMPLE_DT_S, 4)
    if status[0] != 0:
        raise RuntimeError("the truth simulation failed")
    from . import MODEL
    y = {name: tr[0, i, : t.size] for i, name in enumerate(MODEL.output_names)}
    rng = np.random.default_rng(seed)
    frame = pd.DataFrame({
        "time_s": t,
        "reference_m": ref,
        "position_m": np.round(y["lvdt_position_m"] / POSITION_STEP_M) * POSITION_STEP_M,
        "p1_pa": y["p1_pa"] + rng.normal(0.0, NOISE_PA["p1_pa"], t.size),
        "p2_pa": y["p2_pa"] + P2_SENSOR_OFFSET_PA + rng.normal(0.0, NOISE_PA["p2_pa"], t.size),
        "motor_cmd": np.round(y["motor_cmd"]),
    })
    out = Path(out)
    frame.to_csv(out, index=False)
    record = {"effect": effect, "truth": truth, "p2_sensor_offset_pa": P2_SENSOR_OFFSET_PA, "seed": seed}
    Path(str(out) + ".truth.json").write_text(json.dumps(record, indent=1))
    return record


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m sims.models.eha.synth", description=__doc__.split("\n\n")[0])
    ap.add_argument("--effect", default="none", choices=list(EFFECTS))
    ap.add_argument("--load", type=float, default=6000.0, help="load force opposing extension [N]")
    ap.add_argument("--retract-load", type=float, default=2000.0, help="load force opposing retraction [N]")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)
    make_run(Path(args.out), args.effect, args.load, args.retract_load, args.seed)
    print(f"wrote {args.out} and {args.out}.truth.json")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
