"""sims diagnose: hidden-effect cases (generated in another process), clean cases, bad files, the report."""
from __future__ import annotations

import functools
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from sims.diagnose.cli import main as diagnose_main
from sims.diagnose.core import diagnose
from sims.diagnose.report import schema_structure
from sims.models.st_lp.diagnosis import SYNTHETIC_TEST

from worker_pool import map_in_workers

EFFECT_RANGES = SYNTHETIC_TEST["effect_ranges"]
BEHAVIOUR = Path(__file__).parent / "data" / "behaviour"  # recorded --json objects (tests/behaviour_record.py)

DT = None  # generator and diagnosis both under the kernel's error control (default tolerance)
EFFECTS = sorted(EFFECT_RANGES)
# 28 diagnoses by default, cycling through the 16 candidates (effect at a site; every one at least once, the
# first 12 twice: the test keeps its time since the LVDT span and spool stiction joined); DIAGNOSE_CASES=48
# gives 3 each, the sweep docs/diagnosis.md reports (its first 28 cases are these).
N_EFFECT_CASES = int(os.environ.get("DIAGNOSE_CASES", "28"))
CLEAN_SEEDS = (9001, 9002, 9003)


def diagnose_in_workers(tests: list[Path]) -> list[dict]:
    """``diagnose([test], dt_s=DT, keep_traces=False)`` of each file, in worker processes (tests/worker_pool.py:
    the same function on the same file, so the same report; the fits' Python half no longer leaves a core idle)."""
    return map_in_workers(functools.partial(diagnose, dt_s=DT, keep_traces=False), [([str(t)],) for t in tests])


def _generate(tmp: Path, seed: int, effect: str) -> Path:
    """Run the generator in a separate process; the diagnosis only ever sees DIR/test.csv."""
    out = tmp / f"case{seed}"
    subprocess.run([sys.executable, "-m", "sims.diagnose.synth", "--seed", str(seed), "--effect", effect,
                    "--out", str(out)], check=True, capture_output=True)
    return out


@pytest.fixture(scope="module")
def cases(tmp_path_factory):
    """Hidden-effect cases: which effect (cycled, so every effect and site appears) is drawn by the generator from the seed's
    random stream in the other process: seeds map to effects only through truth.json, read after the diagnosis.
    All cases come from one generator call (its start-up paid once: 2.5 s of the 5 s a case cost)."""
    tmp = tmp_path_factory.mktemp("diagnose")
    seeds = [500 + i for i in range(N_EFFECT_CASES)]
    args = [sys.executable, "-m", "sims.diagnose.synth"]
    for i, seed in enumerate(seeds):
        args += ["--seed", str(seed), "--effect", EFFECTS[i % len(EFFECTS)], "--out", str(tmp / f"case{seed}")]
    subprocess.run(args, check=True, capture_output=True)
    results = diagnose_in_workers([tmp / f"case{seed}" / "test.csv" for seed in seeds])
    return [(json.loads((tmp / f"case{seed}" / "truth.json").read_text()), result) for seed, result in zip(seeds, results)]


# Measured (issue 20, before the spool's stiction and the LVDT span joined): 30 of 33 right (the target 90 %), gains 91-99.9 %; the three `stiction` cases answer
# `unexplained`: since issue 16's stick state the fit cost is a needle around the true break-away (J 60 at
# +-2 %, 1 at the truth), which no screen of affordable size finds. The decalibration cases were lost to
# a false minimum the full fit started in (the Gauss-Newton step's linear prediction); see bic_scan.
# The rod's stiction is found by the stick-slip pass (bic_scan.stick_slip_pass: the slow cost, where the trajectory
# cost is a needle around the true break-away; measured 2026-12-22 on seeds 512, 528, 544: break-away within 0.02,
# 0.3 and 0.9 % of the truth, held-out gains 67-69 %). The spool's is not: its stick-slip moves where the valve
# rests through each hold, so even 1 s block means are a needle (docs/diagnosis.md). Those cases must answer
# `unexplained`, never a wrong named cause; the 90 % bar is over the other candidates (26 of 27 measured; over
# all 28 it would be 26 of 28, 92.9 %).
NOT_FOUND = {"stiction@spool"}


class _FakeTest:
    """Enough of a measured test for SlowEvaluator: a 2 kHz grid, one channel, its noise sd, fit and held-out masks."""
    def __init__(self, n: int, sigma: float):
        self.time_s = np.arange(n) * 5e-4
        self.channels = {"position_m": np.zeros(n)}
        self.sigma = {"position_m": sigma}
        self.fit_mask = np.ones(n, bool)
        self.heldout_mask = np.ones(n, bool)


class _FakeEvaluator:
    """Model outputs handed in directly: ``simulate`` returns them as the kernel's (n_sets, n_out, n_samples)."""
    def __init__(self, outputs: np.ndarray, sigma: float):
        self.tests = [_FakeTest(outputs.shape[1], sigma)]
        self.channels = {"position_m": "position_m"}
        self.out_index = {"position_m": 0}
        self.outputs = outputs

    def simulate(self, P, part):
        return [(self.outputs[:, None, :], np.zeros(self.outputs.shape[0], bool))]


def test_slow_cost_keeps_white_noise_at_unit_variance_and_reads_a_slow_error_in_noise_sds():
    """The stick-slip pass's block means (bic_scan.SlowEvaluator), against the hand calculation: white noise of
    sd sigma averaged over m samples has sd sigma / sqrt(m), so rows scaled by sqrt(m) have variance 1; a slow
    model error e (here a constant 0.7 sigma, and a 0.25 Hz sine of rms 0.4 sigma, which a 0.2 s block mean
    attenuates by sinc(pi f T) = sin(0.05 pi) / (0.05 pi)) adds m e^2 to E[row^2], so ``slow_error`` reads e in
    noise sds; a fast error (a 1 kHz sine, the scale of a slip's phase) averages out within each block."""
    from sims.diagnose.bic_scan import SlowEvaluator
    rng = np.random.default_rng(3)
    n, sigma = 2_000_000, 2e-6  # 1000 s at 2 kHz: 5000 blocks of 400 samples
    t = np.arange(n) * 5e-4
    noise = rng.normal(0.0, sigma, n)
    cases = np.stack([noise, noise + 0.7 * sigma, noise + np.sqrt(2) * 0.4 * sigma * np.sin(2 * np.pi * 0.25 * t),
                      noise + 3 * sigma * np.sin(2 * np.pi * 1000 * t)])
    slow = SlowEvaluator(_FakeEvaluator(cases, sigma), window_s=0.2)
    R = slow.residuals(None, "fit")
    assert R.shape == (4, 5000)
    assert np.mean(R[0] ** 2) == pytest.approx(1.0, abs=4 * np.sqrt(2 / 5000))  # chi^2: sd of the mean sqrt(2/N)
    e = slow.slow_error(R)["position_m"]
    assert e[1] == pytest.approx(0.7, abs=0.01)
    assert e[2] == pytest.approx(0.4 * np.sin(0.05 * np.pi) / (0.05 * np.pi), abs=0.005)
    assert e[3] < 0.05  # 1 kHz: a whole number of cycles per block, nothing left but the noise


def test_hidden_effects_verdict_and_gain(cases):
    """Right means the effect and its site: the truth's candidate ("coulomb_friction@spool") is the verdict's."""
    found = [(t, r) for t, r in cases if t["effect"] not in NOT_FOUND]  # the effects that are found at all
    right = [r["candidate"] == t["effect"] for t, r in found]
    lines = [f"{t['effect']:24s} -> {r['candidate']:24s} ({r['site']}) gain {r['gain_pct']:6.1f} %" for t, r in cases]
    print("\n".join(lines))
    assert np.mean(right) >= 0.90, "\n".join(lines)
    assert all(r["cause"] == "unexplained" for t, r in cases if t["effect"] in NOT_FOUND), "\n".join(lines)
    for (t, r), ok in zip(found, right):
        if ok:
            assert r["gain_pct"] >= 50.0, f"{t['effect']}: gain {r['gain_pct']:.1f} %"
    assert {t["effect"] for t, _ in cases} == set(EFFECTS)


def test_hidden_effects_parameters_recovered(cases):
    """The fitted effect parameters sit near the truth (within 4 sds from the Jacobian or 15 %)."""
    checked = 0
    for t, r in cases:
        if r["candidate"] != t["effect"] or t["effect"] in ("decalibration", "spring_loss", "supply_pressure_drop"):
            continue  # multi-parameter effects: the parameters trade off; the trace is what must match
        fitted = r["ranking"][0]
        for name, value in fitted["params"].items():
            true = t["overrides"][name]
            tol = max(4 * fitted["params_sd"][name], 0.15 * abs(true))
            assert abs(value - true) <= tol, (t["effect"], name, value, true)
            checked += 1
    assert checked >= 15


@pytest.fixture(scope="module")
def clean_cases(tmp_path_factory):
    """The clean cases, from one generator call; a test that alters one copies it first (``_copy``)."""
    tmp = tmp_path_factory.mktemp("clean")
    args = [sys.executable, "-m", "sims.diagnose.synth", "--effect", "none"]
    for seed in CLEAN_SEEDS:
        args += ["--seed", str(seed), "--out", str(tmp / f"case{seed}")]
    subprocess.run(args, check=True, capture_output=True)
    return {seed: tmp / f"case{seed}" for seed in CLEAN_SEEDS}


@pytest.fixture(scope="module")
def clean_diagnoses(clean_cases):
    """The clean cases' diagnoses (discovery on by default after `none`), side by side in worker processes."""
    return dict(zip(CLEAN_SEEDS, diagnose_in_workers([clean_cases[seed] / "test.csv" for seed in CLEAN_SEEDS])))


def _copy(case: Path, to: Path) -> Path:
    import shutil
    return Path(shutil.copytree(case, to))


@pytest.mark.parametrize("seed", CLEAN_SEEDS)
def test_clean_cases_are_none(clean_diagnoses, seed):
    r = clean_diagnoses[seed]
    assert r["cause"] == "none", r["checks"]
    # discovery ran (by default after `none`) and kept no term: no absorbed effect is invented on clean data
    assert r["discovery"]["terms"] == [], r["discovery"]["trail"]
    assert r["gain_pct"] == 0.0


@pytest.mark.parametrize("coulomb,breakaway,extra,expected", [
    (150.0, 150.0, 0.0, (150.0, 150.0)),      # no term: the physical levels exactly
    (150.0, 150.0, -100.0, (250.0, 250.0)),   # k < 0: 100 N more friction on both levels
    (150.0, 400.0, -100.0, (250.0, 500.0)),   # the stiction above Coulomb is kept (250 N), not added to
    (150.0, 300.0, 200.0, (0.0, 100.0)),      # k > Fc: Coulomb floored at 0, break-away 300 - 200
    (150.0, 160.0, 170.0, (0.0, 0.0)),        # both floored (Fs >= Fc >= 0)
])
def test_discovered_sgn_v_term_is_a_friction_level(coulomb, breakaway, extra, expected):
    """st_lp's sgn(v) discovery terms raise both friction levels by -k (rhs.discovered_friction_levels): by hand,
    Fc' = max(Fc - k, 0), Fs' = max(Fs - k, Fc')."""
    from sims.models.st_lp.rhs import discovered_friction_levels
    assert discovered_friction_levels(coulomb, breakaway, extra) == pytest.approx(expected, abs=1e-12)


def test_discovery_writes_out_a_sensor_non_linearity(clean_cases, tmp_path):
    """An effect outside the vocabulary, a quadratic LVDT non-linearity (+0.5 /m (y - 25 mm)^2, up to 0.1 mm):
    no named effect explains it (`unexplained`), and discovery finds a term in the LVDT's output equation,
    quadratic in the rod position, with the right sign and size, that removes at least half of the held-out
    error above the noise."""
    case = _copy(clean_cases[CLEAN_SEEDS[1]], tmp_path / "nonlinear")
    frame = pd.read_csv(case / "test.csv")
    frame["position_m"] += 0.5 * (frame["position_m"] - 0.025) ** 2
    frame.to_csv(case / "test.csv", index=False, float_format="%.9g")
    r = diagnose([str(case / "test.csv")], dt_s=DT, keep_traces=False)
    assert r["cause"] == "unexplained", r["checks"]
    terms = r["discovery"]["terms"]
    lvdt = [t for t in terms if t["site"] == "LVDT output"]
    assert lvdt, r["discovery"]["trail"]
    square = [t for t in lvdt[0]["terms"] if t["feature"] == "square"]
    assert square and square[0]["coefficient"] == pytest.approx(0.5, rel=0.2), lvdt[0]["expression"]
    assert lvdt[0]["heldout"]["excess_removed"] >= 0.5
    assert "non-linearity of the LVDT" in lvdt[0]["resembles"]
    assert sum(len(t["terms"]) for t in terms) <= 3


# Effects outside the vocabulary (SYNTHETIC_TEST["out_of_vocabulary"], made by the generator in another process
# through st_lp's discovery extension parameters): effect -> (site, feature, sign of its coefficient). The test
# pattern is repeated twice (16.8 s) so that the fitted part (the first 60 %) holds a whole cycle with its
# fast step at 6.4 s: on the 8.4 s pattern only the held-out part has the step, and quadratic damping is then
# seen at one ramp speed only, where it cannot be told from viscous or Coulomb friction; at 12 s the
# position-dependent friction came out as a lift-dependent load ((y/stroke)^2, -1572 N: the same size).
CHAMBERS = ("cap chamber continuity", "rod chamber continuity", "piston (both chamber continuities)")
# effect -> (sites accepted, features accepted, sign of the coefficient, the size checked against the truth).
# The leak is made across the piston (out of the cap chamber, into the rod chamber); without the chamber
# pressures among the rig's channels its footprint on the position, the load pin and the pilot pressure is
# nearly the same as a leak out of one chamber (measured: a rod-chamber sqrt term of the same sign), so any
# chamber continuity is the right equation, the feature must be the orifice-like sqrt|dp| and its size is
# not checked.
# Backlash (a play b in the rod-lever pin, held shut by the linkage's load: the lever follows the rod at y - b/2) is
# written in the lever kinematics as an offset of the rod pin, expected -b/2 (the hidden truth's own relation, not
# a fitted figure); it moves the spring's lift, so its footprint is on the load pin, not on the LVDT (2 mm: 33 N on
# the pin, 2 um on the rod): the error above the noise is measured on the load pin.
OUT_OF_VOCABULARY = {
    "quadratic_damping": (("rod force balance",), ("v|v|",), -1.0, True),
    "position_dependent_friction": (("rod force balance",), ("sgn(v) y/stroke",), -1.0, True),
    "pressure_dependent_leakage": (CHAMBERS, ("sqrt|p1 - p2|", "sqrt|p2 - p1|"), -1.0, False),
    "backlash": (("lever kinematics",), ("offset",), -1.0, True),
}
# the coefficient the right term must have, from the truth's overrides (default: the hidden extension parameter itself)
OOV_EXPECTED = {"backlash": lambda overrides: -0.5 * overrides["lever_backlash_m"]}
# a magnitude set instead of the seed's draw: seed 64 draws a 0.56 mm play, whose footprint the calibrated guide mass
# takes down to the load pin's noise (held-out RMSE 5.02 N against its 5.08 N estimate: no error above the noise
# for the gain check to measure, though the right term is found and pays 212 score points); 1.5 mm, inside the
# generator's 0.5-2 mm range, leaves 5.31 N (measured, docs/diagnosis.md)
# a second position-dependent friction case, 5x below the generator's range (-2500 to -1500 N): a small effect is
# found as reliably as a large one (by hand, seeds 65-68 drawn in the range and -800 N at seed 69 pass too)
OOV_EFFECT = {"position_dependent_friction_300n": "position_dependent_friction"}  # case -> effect (default: itself)
OOV_CASES = sorted([*OUT_OF_VOCABULARY, *OOV_EFFECT])
OOV_SET = {"backlash": ("lever_backlash_m=0.0015",), "position_dependent_friction_300n": ("extra_rod_force_sgn_v_x_n=-300",)}
OOV_CHANNEL = {"backlash": "force_n"}  # the channel whose held-out error above the noise is checked (default position_m)
# one seed per case, fixed (the first three as they were when the cases were the sorted list's 61, 62, 63)
OOV_SEEDS = {"position_dependent_friction": 61, "pressure_dependent_leakage": 62, "quadratic_damping": 63, "backlash": 64,
             "position_dependent_friction_300n": 70}
OOV_DURATION_S = 16.8


def _oov_hidden(effect: str, overrides: dict) -> float:
    if effect in OOV_EXPECTED:
        return OOV_EXPECTED[effect](overrides)
    return [v for n, v in overrides.items() if n.startswith("extra_")][0]


# Position-dependent rod friction -F1 sgn(v) y/stroke was a known failure until 2026-12-22: the cheap ranking put a
# lift-dependent load (y/stroke)^2 first (the test pattern reaches its high holds from below and its low ones from
# above, so a friction growing with lift looks like a downward load growing with lift); discovery now refits its
# best four candidates and keeps the best refitted one (docs/diagnosis.md).
# Backlash: the play lightens the load at the pin by k (b/a)^2 b/2 (a lower spring preload or a lighter guide on this
# rig), the calibration takes most of it as a lighter guide and the residuals are white (the named rule says `none`);
# discovery, run by default after `none` too (st_lp's DiagnosisSetup.discover_after), finds the offset in the lever
# kinematics and, as it pays the held-out margin over the baseline and over the best named candidate, the verdict
# becomes `unexplained`.
# A known failure runs only when asked (DIAGNOSE_OOV_ALL=1).
OOV_KNOWN_FAILURES: dict = {}  # none since position-dependent friction is found (discover.TRIES_PER_STEP 2 -> 4)
OOV_RUN = [c for c in OOV_CASES if c not in OOV_KNOWN_FAILURES or os.environ.get("DIAGNOSE_OOV_ALL")]


@pytest.fixture(scope="module")
def out_of_vocabulary_cases(tmp_path_factory):
    """The out-of-vocabulary cases run (one generator call, plus one per OOV_SET case), each diagnosed with the
    default discovery (after `none` or `unexplained`)."""
    tmp = tmp_path_factory.mktemp("oov")
    args = [sys.executable, "-m", "sims.diagnose.synth", "--duration", str(OOV_DURATION_S)]
    drawn = [e for e in OOV_RUN if e not in OOV_SET]
    for case in drawn:  # a case's seed is its own (OOV_SEEDS): the same case either way
        args += ["--seed", str(OOV_SEEDS[case]), "--effect", OOV_EFFECT.get(case, case), "--out", str(tmp / case)]
    if drawn:
        subprocess.run(args, check=True, capture_output=True)
    for case in sorted(set(OOV_RUN) & set(OOV_SET)):  # --set applies to every case of a call: one call each
        sets = [a for v in OOV_SET[case] for a in ("--set", v)]
        subprocess.run([sys.executable, "-m", "sims.diagnose.synth", "--duration", str(OOV_DURATION_S), "--seed",
                        str(OOV_SEEDS[case]), "--effect", OOV_EFFECT.get(case, case), "--out", str(tmp / case), *sets],
                       check=True, capture_output=True)
    results = diagnose_in_workers([tmp / case / "test.csv" for case in OOV_RUN])  # discovery by default
    return {case: (json.loads((tmp / case / "truth.json").read_text()), r) for case, r in zip(OOV_RUN, results)}


@pytest.mark.parametrize("case", [
    pytest.param(c, marks=pytest.mark.xfail(strict=True, reason=OOV_KNOWN_FAILURES[c]))
    if c in OOV_KNOWN_FAILURES else c for c in OOV_CASES])
def test_out_of_vocabulary_effect_is_discovered_in_its_equation(out_of_vocabulary_cases, case):
    """No named effect explains it (`unexplained`); discovery writes a term in the right equation, on the right
    state (feature), with the sign of the hidden effect and within 30 % of its size (OOV_EXPECTED: the size the
    truth implies), which removes at least half of the held-out error above the noise on the channel the effect
    shows on (OOV_CHANNEL: the position, the load pin for backlash); at most three terms in all."""
    if case not in out_of_vocabulary_cases:
        pytest.skip("a known failure, run with DIAGNOSE_OOV_ALL=1")
    effect = OOV_EFFECT.get(case, case)
    truth, r = out_of_vocabulary_cases[case]
    sites, features, sign, sized = OUT_OF_VOCABULARY[effect]
    channel = OOV_CHANNEL.get(effect, "position_m")
    d = r["discovery"]
    hidden = _oov_hidden(effect, truth["overrides"])
    lines = "\n".join(f"{t['site']}: {t['expression']}" for t in d["terms"]) + f"\ntrail {d['trail']}"
    h = d.get("heldout_channels", {}).get(channel, {})
    print(f"\n{case}: verdict {r['cause']}; truth {[(n, v) for n, v in truth['overrides'].items() if n not in r['baseline']['params']]}"
          f" (expected coefficient {hidden:.4g})\n{lines}\n"
          f"held-out {channel} RMSE {h.get('rmse_before', 0):.4g} -> {h.get('rmse_after', 0):.4g}, "
          f"excess removed {h.get('excess_removed', 0):.3f}; score {d['heldout_score']}")
    assert r["cause"] == "unexplained", r["checks"]
    found = [(t, x) for t in d["terms"] if t["site"] in sites for x in t["terms"] if x["feature"] in features]
    assert found, lines
    term, x = found[0]
    assert np.sign(x["coefficient"]) == sign == np.sign(hidden), lines
    if sized:
        assert x["coefficient"] == pytest.approx(hidden, rel=0.3), lines
    assert d["heldout_channels"][channel]["excess_removed"] >= 0.5, lines
    assert sum(len(t["terms"]) for t in d["terms"]) <= 3
    assert d["heldout_score"]["after"] <= d["heldout_score"]["before"] - 50.0
    assert term["extension"]["usable"] and x["parameter"][0] in r["override"]


def test_cli_json_out_and_override(tmp_path, capsys):
    case = _generate(tmp_path, 777, "sensor_lag")
    out = tmp_path / "report"
    rc = diagnose_main(["--model", "st_lp", "--data", str(case / "test.csv"), "--out", str(out), "--json"])
    assert rc == 0
    obj = json.loads(capsys.readouterr().out)
    assert {"cause", "ranking", "baseline", "extended", "gain_pct"} <= set(obj)
    assert obj["cause"] == "sensor_lag"
    assert {"effect", "score", "heldout_rmse", "params"} <= set(obj["ranking"][0])
    # one schema for every model: the same key structure as the recorded eha diagnosis
    eha = json.loads((BEHAVIOUR / "diagnosis_eha_synth_leakage.json").read_text())
    assert schema_structure(obj) == schema_structure(eha)
    assert obj["extended"]["heldout_rmse"] < obj["baseline"]["heldout_rmse"]
    for f in ("report.html", "diagnosis.png", "diagnosis.json", "override.yaml"):
        assert (out / f).exists()
    import yaml
    over = yaml.safe_load((out / "override.yaml").read_text())
    from sims.models import get_model
    table = get_model("st_lp").table
    for name, value in over["parameters"].items():
        table.check_value(name, value, "override")
    assert "lvdt_time_constant_s" in over["parameters"]
    # the text report names the verdict and its site (rendered from the same result: a second diagnosis
    # cost 15 s), and a file whose sidecar names its model needs no --model
    from sims.diagnose import bic_scan
    from sims.diagnose.core import default_model
    assert "verdict: sensor_lag at the LVDT" in bic_scan.text(obj)
    assert default_model([str(case / "test.csv")])[0] == "st_lp"


def test_exact_channel_does_not_make_clean_data_unexplained(clean_cases, tmp_path):
    """A digitally logged (noise-free) supply pressure with a 15 Pa model mismatch: its noise estimate alone is
    ~1e-3 Pa (the mismatch 25,000 noise sds); floored by 12 bits of its full scale (58 Pa) the case is clean."""
    case = _copy(clean_cases[CLEAN_SEEDS[0]], tmp_path / "exact")
    truth = json.loads((case / "truth.json").read_text())
    frame = pd.read_csv(case / "test.csv")
    frame["p_supply_pa"] = truth["overrides"]["supply_pressure_pa"] - 15.0 * frame["position_m"] / 0.05
    frame.to_csv(case / "test.csv", index=False, float_format="%.9g")
    meta = yaml.safe_load((case / "test.csv.meta.yaml").read_text())
    del meta["resolution"]["p_supply_pa"]  # not declared: the default floor applies
    (case / "test.csv.meta.yaml").write_text(yaml.safe_dump(meta))
    r = diagnose([str(case / "test.csv")], dt_s=DT, keep_traces=False)
    assert r["cause"] == "none", r["checks"]
    sigma = r["split"][0]["noise_sd"]["p_supply_pa"]
    assert sigma == pytest.approx(frame["p_supply_pa"].abs().max() / 2 ** 12 / np.sqrt(12), rel=1e-9)


def test_noise_floor_of_a_coarse_channel(tmp_path):
    """A channel quantised far above its noise (a load pin read in 100 N steps, 5 N of noise, holding): its
    samples barely change, so the second-difference estimate alone is far below the quantisation noise
    q / sqrt(12) and the channel would dominate the fit; the declared resolution floors it there (neither
    dominating nor vanishing), the default is 12 bits of the largest reading, and a bad declaration is one line."""
    rng = np.random.default_rng(1)
    step = 100.0
    coarse = np.round((3020.0 + rng.normal(0.0, 5.0, 4000)) / step) * step
    from sims.diagnose.data import channel_resolution, floored_noise_sigma, noise_sigma
    assert noise_sigma(coarse) < 0.1 * step / np.sqrt(12)
    resolution, where = channel_resolution("x.csv", {"resolution": {"force_n": step}}, "force_n", coarse)
    assert (resolution, where) == (step, "declared")
    assert floored_noise_sigma(coarse, resolution) == pytest.approx(step / np.sqrt(12))
    assert channel_resolution("x.csv", {}, "force_n", coarse) == (3000.0 / 4096, "default")
    f = _bad(tmp_path, "ok.csv", _good_frame())
    Path(str(f) + ".meta.yaml").write_text("resolution: {position_m: -1}\n")
    assert diagnose_main(["--data", str(f)]) == 2


def test_json_schema_is_one_for_every_model():
    """The recorded --json objects of an st_lp and an eha diagnosis (tests/behaviour_record.py) have the same
    key structure under the common schema (sims.diagnose.report.SCHEMA, docs/diagnosis.md)."""
    st_lp = json.loads((BEHAVIOUR / "diagnosis_st_lp_leakage.json").read_text())
    eha = json.loads((BEHAVIOUR / "diagnosis_eha_synth_leakage.json").read_text())
    assert schema_structure(st_lp) == schema_structure(eha)
    assert st_lp["ranking"] and eha["ranking"]
    with pytest.raises(ValueError, match="heldout_rmse"):
        schema_structure({**st_lp, "baseline": {k: v for k, v in st_lp["baseline"].items() if k != "heldout_rmse"}})


def test_screen_covers_each_parameters_whole_range():
    """The screen's magnitude grid reaches both bounds of every effect parameter, log-spaced over decades."""
    from sims.diagnose import bic_scan
    from sims.diagnose.fit import Knob
    from sims.models.st_lp.diagnosis import CANDIDATES
    for effect, params in CANDIDATES.items():
        for name, s in params.items():
            knob = Knob(name, s["start"], s["scale"], (s["lo"] - s["start"]) / s["scale"], (s["hi"] - s["start"]) / s["scale"], False)
            values = s["start"] + s["scale"] * bic_scan.magnitude_grid(knob)
            assert values.max() == pytest.approx(s["hi"]) if s["hi"] > s["start"] else values.max() < s["start"], (effect, name)
            assert values.min() == pytest.approx(s["lo"]) if s["lo"] < s["start"] else values.min() > s["start"], (effect, name)
    leak = CANDIDATES["internal_leakage"]["piston_leakage_m3_s_pa"]
    grid = bic_scan.magnitude_grid(Knob("leak", 0.0, leak["scale"], 0.0, leak["hi"] / leak["scale"], False))
    assert np.all(np.diff(np.log(grid)) < np.log(2.5))  # at most x2.5 between neighbours over 2.7 decades


def test_large_leakage_is_named(tmp_path):
    """A piston leakage of 1.5e-9 m^3/(s Pa), 19x the top of the generator's detectable range (8e-11) and
    beyond the 30 scale steps the screen looked before issue 20, is named and sized."""
    out = tmp_path / "large"
    subprocess.run([sys.executable, "-m", "sims.diagnose.synth", "--seed", "31", "--effect", "internal_leakage",
                    "--set", "piston_leakage_m3_s_pa=1.5e-9", "--out", str(out)], check=True, capture_output=True)
    r = diagnose([str(out / "test.csv")], dt_s=DT, keep_traces=False)
    assert r["cause"] == "internal_leakage", r["checks"]
    assert r["ranking"][0]["params"]["piston_leakage_m3_s_pa"] == pytest.approx(1.5e-9, rel=0.05)
    assert r["gain_pct"] >= 90.0


def test_two_files_last_held_out(tmp_path):
    a = _generate(tmp_path / "a", 801, "steam_force")
    b = _copy(a, tmp_path / "b")  # the same test run twice (the generator would give the same file)
    r = diagnose([str(a / "test.csv"), str(b / "test.csv")], dt_s=DT, keep_traces=False)
    assert r["split"][1]["fit_s"] is None and r["split"][0]["heldout_s"] is None
    assert r["cause"] == "steam_force"


def _bad(tmp_path, name, frame, text=None):
    p = tmp_path / name
    if text is not None:
        p.write_text(text)
    else:
        frame.to_csv(p, index=False)
    return p


def _good_frame(n=1000):
    t = np.arange(n) / 2000.0
    return pd.DataFrame({"time_s": t, "command_ma": np.full(n, 12.0), "position_m": np.full(n, 0.025)})


@pytest.mark.parametrize("kind, expect", [
    ("missing_position", "missing required column 'position_m'"),
    ("missing_command", "missing command column"),
    ("text", "column 'position_m', row 12: not a number"),
    ("nan", "column 'position_m', row 7: NaN or inf"),
    ("time", "column 'time_s', row 5: time not strictly increasing"),
    ("range", "column 'command_ma', row 3: 30 mA outside"),
    ("short", "fewer than the 400 needed"),
    ("reference", "st_lp needs command_ma or command_frac"),
    ("nofile", "file not found"),
])
def test_bad_files_one_line_error(tmp_path, capsys, kind, expect):
    f = _good_frame()
    if kind == "missing_position":
        f = f.drop(columns="position_m")
    elif kind == "missing_command":
        f = f.drop(columns="command_ma")
    elif kind == "text":
        f["position_m"] = f["position_m"].astype(object)
        f.loc[10, "position_m"] = "abc"
    elif kind == "nan":
        f.loc[5, "position_m"] = np.nan
    elif kind == "time":
        f.loc[3, "time_s"] = f.loc[2, "time_s"]
    elif kind == "range":
        f.loc[1, "command_ma"] = 30.0
    elif kind == "short":
        f = f.iloc[:100]
    elif kind == "reference":
        f = f.rename(columns={"command_ma": "reference_m"})
    path = tmp_path / "missing.csv" if kind == "nofile" else _bad(tmp_path, f"{kind}.csv", f)
    rc = diagnose_main(["--data", str(path)])
    err = capsys.readouterr().err.strip()
    assert rc == 2
    assert len(err.splitlines()) == 1 and expect in err and str(path) in err, err


def test_bad_arguments(tmp_path, capsys):
    f = _bad(tmp_path, "ok.csv", _good_frame())
    assert diagnose_main(["--data", str(f), "--model", "camless"]) == 2
    assert "diagnosis is declared for st_lp" in capsys.readouterr().err
    assert diagnose_main(["--data", str(f), "--out", str(tmp_path / "no" / "such" / "dir")]) == 2
    assert "--out" in capsys.readouterr().err
