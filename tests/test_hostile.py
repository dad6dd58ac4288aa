"""A corpus of hostile inputs, generated in temporary folders, across every CLI entry point.

Each case must be answered as promised: exit status 2, exactly one line on stderr
naming the file / key path / column / flag, no traceback, nothing written to the
output. Campaign files, includes, manifests, sidecars, traces, rating tables,
results folders and command-line values are all covered; the cases run in
process (``main(argv)``), a handful also as real subprocesses.

Run on its own: ``python -m pytest tests/test_hostile.py -q`` (the case count is
printed by ``test_corpus_size``).
"""
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from fmea.cli import main as fmea_main
from sims.campaign.run import run_campaign
from sims.campaign.schema import load_campaign
from sims.cli import main as sims_main

CAMPAIGN = textwrap.dedent("""\
    name: hostile
    description: a small valid campaign the corpus mutates
    model: st_lp
    profile: {name: consecutive_ramps, settings: {ramp_s: 1.0, hold_s: 0.5}}
    duration: 3.0
    samples: 40
    seed: 11
    sampling: random
    chunk_size: 20
    parameters:
      supply_pressure_pa: 8.0e+5
    tolerances:
      friction_coulomb_rod_n: {dist: uniform, low: 100, high: 250}
    faults:
      leakage: {probability: 0.3, severity: 0.8, onset: {drift: {start_s: 0.5, end_s: 2.0}}}
      decalibration: {probability: 0.3, severity: {dist: uniform, low: 0.0, high: 1.0}, onset: {time_s: 1.0}}
    criteria:
      - {name: tracking, metric: tracking_error_max_m, op: ">", threshold: 4 % stroke, effect: position error}
      - {name: offset, metric: steady_state_error_m, abs: true, op: ">", threshold: 0.02, effect: offset}
    monitors:
      position_deviation: {band: 3.5 % stroke, delay_s: 0.3}
      pressure_band: {band_pa: 15000, delay_s: 0.2}
    fmea:
      mission_time_h: 8760
    """)

BOMB = "a: &a [x,x,x,x,x,x,x,x,x,x]\n" + "".join(
    f"{chr(98 + i)}: &{chr(98 + i)} [{', '.join(['*' + chr(97 + i)] * 10)}]\n" for i in range(8))


def sub(old, new, count=1):
    def f(text):
        assert text.count(old) >= 1, old
        return text.replace(old, new, count)
    return f


def add(line):
    return lambda text: text + line + "\n"


def block(key, new):
    """Replace the top-level block ``key:`` (its line and the indented lines under it) with ``new``."""
    def f(text):
        lines = text.splitlines()
        i = next(i for i, ln in enumerate(lines) if ln.startswith(key + ":"))
        j = i + 1
        while j < len(lines) and lines[j].startswith(" "):
            j += 1
        return "\n".join(lines[:i] + [new] + lines[j:]) + "\n"
    return f


# (case id, mutation of the campaign text (or bytes), fragment the one line must contain)
CAMPAIGN_CASES = [
    ("non_utf8", lambda t: t.replace("a small valid", "a small \udce9 valid").encode("utf-8", "surrogateescape"), "not UTF-8"),
    ("nul_byte", sub("a small valid", "a small \x00 valid"), "NUL"),
    ("dup_top_key", add("seed: 12"), "seed: duplicate key"),
    ("dup_nested_key", sub("  supply_pressure_pa: 8.0e+5", "  supply_pressure_pa: 8.0e+5\n  supply_pressure_pa: 9.0e+5"),
     "parameters.supply_pressure_pa: duplicate key"),
    ("dup_fault", sub("  decalibration:", "  leakage: {probability: 0.1, severity: 0.1}\n  decalibration:"),
     "faults.leakage: duplicate key"),
    ("alias_bomb", lambda t: t.replace("description: a small valid campaign the corpus mutates\n", "") + BOMB.replace(
        "a: &a", "description: &a").replace("*a", "*a"), "alias"),
    ("alias_expansion", lambda t: t.replace("description: a small valid campaign the corpus mutates\n", "")
     + "x0: &x0 [" + ",".join(["v"] * 60) + "]\n" + "".join(f"x{i}: &x{i} [*x{i - 1},*x{i - 1},*x{i - 1},*x{i - 1},*x{i - 1}]\n"
                                                             for i in range(1, 12)), "more than"),
    ("deep_20000", lambda t: t + "x: " + "[" * 20000 + "]" * 20000 + "\n", "nested deeper than"),
    ("deep_40_maps", lambda t: t + "x: " + "{a: " * 40 + "1" + "}" * 40 + "\n", "nested deeper than"),
    ("yaml_syntax", add("x: [unclosed"), "not valid YAML at line"),
    ("yaml_tab_indent", add("x:\n\t- 1"), "not valid YAML"),
    ("python_tag", add("x: !!python/object/apply:os.system [ls]"), "unsupported YAML tag"),
    ("custom_tag", add("x: !secret 5"), "unsupported YAML tag"),
    ("list_key", add("? [a, b]\n: 1"), "a mapping key must be a plain value"),
    ("top_level_list", lambda t: "- 1\n- 2\n", "must be a mapping"),
    ("top_level_scalar", lambda t: "just text\n", "must be a mapping"),
    ("empty_file", lambda t: "", "empty file"),
    ("only_comment", lambda t: "# nothing\n", "empty file"),
    ("unknown_top_key", add("bogus: 3"), "bogus: unknown key"),
    ("int_top_key", add("5: x"), "a key must be a word"),
    ("tolerances_list", sub("tolerances:\n  friction_coulomb_rod_n: {dist: uniform, low: 100, high: 250}",
                            "tolerances: [friction_coulomb_rod_n]"), "tolerances: must be a mapping"),
    ("faults_list", block("faults", "faults: [leakage]"), "faults: must be a mapping"),
    ("criteria_mapping", block("criteria", "criteria: {a: 1}"), "criteria: must be a list"),
    ("criteria_text", block("criteria", "criteria: tracking"), "criteria: must be a list"),
    ("parameters_list", sub("parameters:\n  supply_pressure_pa: 8.0e+5", "parameters: [supply_pressure_pa]"),
     "parameters: must be a mapping"),
    ("settings_list", sub("settings: {ramp_s: 1.0, hold_s: 0.5}", "settings: [1.0, 0.5]"), "profile.settings: must be a mapping"),
    ("profile_list", sub("profile: {name: consecutive_ramps, settings: {ramp_s: 1.0, hold_s: 0.5}}", "profile: [step]"),
     "profile: must be a mapping"),
    ("profile_name_list", sub("{name: consecutive_ramps,", "{name: [consecutive_ramps],"), "profile.name: must be text"),
    ("profile_unknown", sub("{name: consecutive_ramps,", "{name: consecutive_rams,"), "unknown profile"),
    ("samples_true", sub("samples: 40", "samples: true"), "samples: must be a positive integer"),
    ("samples_text", sub("samples: 40", 'samples: "40"'), "samples: must be a positive integer"),
    ("samples_float", sub("samples: 40", "samples: 40.5"), "samples: must be a positive integer"),
    ("samples_sci", sub("samples: 40", "samples: 1e12"), "samples: must be a positive integer"),
    ("samples_zero", sub("samples: 40", "samples: 0"), "samples: must be a positive integer"),
    ("samples_huge", sub("samples: 40", "samples: 1000000000000"), "--max-disk-gb"),
    ("chunk_zero", sub("chunk_size: 20", "chunk_size: 0"), "chunk_size: must be a positive integer"),
    ("chunk_huge", lambda t: t.replace("chunk_size: 20", "chunk_size: 100000000").replace("samples: 40", "samples: 100000000"),
     "--max-memory-gb"),
    ("chunk_one_many", lambda t: t.replace("chunk_size: 20", "chunk_size: 1").replace("samples: 40", "samples: 100000000"),
     "--max-disk-gb"),
    ("seed_negative", sub("seed: 11", "seed: -1"), "seed: must be an integer"),
    ("seed_true", sub("seed: 11", "seed: true"), "seed: must be an integer"),
    ("seed_huge", sub("seed: 11", "seed: 1180591620717411303424"), "seed: must be an integer"),
    ("seed_float", sub("seed: 11", "seed: 1.5"), "seed: must be an integer"),
    ("sampling_int", sub("sampling: random", "sampling: 5"), "sampling: must be one of"),
    ("dt_zero", add("solver: {dt: 0}"), "solver.dt: must be > 0"),
    ("dt_nan", add("solver: {dt: .nan}"), "solver.dt: must be finite"),
    ("dt_text", add('solver: {dt: "0.001"}'), "solver.dt: must be a number"),
    ("dt_big", add("solver: {dt: 1.0}"), "solver.dt: must be <= 0.01"),
    ("dt_tiny", add("solver: {dt: 1.0e-12}"), "--max-memory-gb"),
    ("dt_top_level", add("dt: 0.001"), "dt"),
    ("dt_and_rtol", add("solver: {dt: 0.001, rtol: 1.0e-4}"), "not both"),
    ("rtol_zero", add("solver: {rtol: 0}"), "solver.rtol: must be >= 1e-12"),
    ("rtol_big", add("solver: {rtol: 0.5}"), "solver.rtol: must be <= 0.1"),
    ("atol_negative", add("solver: {atol: -1.0e-6}"), "solver.atol: must be > 0"),
    ("solver_unknown_key", add("solver: {rtl: 1.0e-4}"), "solver"),
    ("duration_negative", sub("duration: 3.0", "duration: -1"), "duration: must be > 0"),
    ("duration_inf", sub("duration: 3.0", "duration: .inf"), "duration: must be finite"),
    ("duration_huge", sub("duration: 3.0", "duration: 1.0e+7"), "duration: must be <= 3600"),
    ("duration_bool", sub("duration: 3.0", "duration: false"), "duration: must be a number"),
    ("param_fault", sub("  supply_pressure_pa: 8.0e+5", "  fault_leakage_severity: 1"), "faults section"),
    ("param_fault_onset", sub("  supply_pressure_pa: 8.0e+5", "  fault_leakage_onset_s: 1.0"), "faults section"),
    ("param_true", sub("supply_pressure_pa: 8.0e+5", "supply_pressure_pa: true"), "parameters.supply_pressure_pa"),
    ("param_quoted", sub("supply_pressure_pa: 8.0e+5", 'supply_pressure_pa: "7.5e5"'), "parameters.supply_pressure_pa"),
    ("param_nan", sub("supply_pressure_pa: 8.0e+5", "supply_pressure_pa: .nan"), "parameters.supply_pressure_pa"),
    ("param_inf", sub("supply_pressure_pa: 8.0e+5", "supply_pressure_pa: 1e999"), "parameters.supply_pressure_pa"),
    ("param_range", sub("supply_pressure_pa: 8.0e+5", "supply_pressure_pa: -5"), "outside its allowed range"),
    ("param_unknown", sub("supply_pressure_pa: 8.0e+5", "suply_pressure_pa: 8.0e+5"), "unknown parameter"),
    ("param_list", sub("supply_pressure_pa: 8.0e+5", "supply_pressure_pa: [1, 2]"), "parameters.supply_pressure_pa"),
    ("ramp_negative", sub("ramp_s: 1.0", "ramp_s: -4"), "profile.settings.ramp_s"),
    ("ramp_nan", sub("ramp_s: 1.0", "ramp_s: .nan"), "profile.settings.ramp_s"),
    ("ramp_zero", sub("ramp_s: 1.0", "ramp_s: 0"), "profile.settings.ramp_s"),
    ("ramp_inf", sub("ramp_s: 1.0", "ramp_s: .inf"), "profile.settings.ramp_s"),
    ("ramp_text", sub("ramp_s: 1.0", 'ramp_s: "1.0"'), "profile.settings.ramp_s"),
    ("ramp_bool", sub("ramp_s: 1.0", "ramp_s: true"), "profile.settings.ramp_s"),
    ("ramp_long", sub("ramp_s: 1.0", "ramp_s: 5000"), "profile.settings.ramp_s"),
    ("high_84mA", sub("ramp_s: 1.0,", "ramp_s: 1.0, high: 5.0,"), "profile.settings.high"),
    ("low_negative", sub("ramp_s: 1.0,", "ramp_s: 1.0, low: -0.5,"), "profile.settings.low"),
    ("hold_negative", sub("hold_s: 0.5", "hold_s: -0.5"), "profile.settings.hold_s"),
    ("setting_unknown", sub("hold_s: 0.5", "hold_secs: 0.5"), "profile.settings.hold_secs"),
    ("setting_ref", sub("hold_s: 0.5", "hold_s: $ramp_s"), "profile.settings.hold_s"),
    ("sine_f0", sub("{name: consecutive_ramps, settings: {ramp_s: 1.0, hold_s: 0.5}}", "{name: sine, settings: {frequency_hz: 0}}"),
     "profile.settings.frequency_hz"),
    ("sine_f_negative", sub("{name: consecutive_ramps, settings: {ramp_s: 1.0, hold_s: 0.5}}",
                            "{name: sine, settings: {frequency_hz: -1}}"), "profile.settings.frequency_hz"),
    ("sine_amplitude", sub("{name: consecutive_ramps, settings: {ramp_s: 1.0, hold_s: 0.5}}",
                           "{name: sine, settings: {amplitude: 0.6}}"), "profile.settings.amplitude"),
    ("sine_cycles", sub("{name: consecutive_ramps, settings: {ramp_s: 1.0, hold_s: 0.5}}",
                        "{name: sine, settings: {cycles: 1.0e+9, frequency_hz: 1000}}"), "profile.settings.cycles"),
    ("step_end", sub("{name: consecutive_ramps, settings: {ramp_s: 1.0, hold_s: 0.5}}", "{name: step, settings: {end: 2}}"),
     "profile.settings.end"),
    ("trip_dump_negative", sub("{name: consecutive_ramps, settings: {ramp_s: 1.0, hold_s: 0.5}}",
                               "{name: trip, settings: {dump_s: -0.05}}"), "profile.settings.dump_s"),
    ("thr_inf_pct", sub("threshold: 4 % stroke", "threshold: 1e999 % stroke"), "criteria[0].threshold"),
    ("thr_bad_pct", sub("threshold: 4 % stroke", 'threshold: "1.2.3 % stroke"'), "criteria[0].threshold"),
    ("thr_big_pct", sub("threshold: 4 % stroke", "threshold: 200 % stroke"), "criteria[0].threshold"),
    ("thr_nan_pct", sub("threshold: 4 % stroke", "threshold: nan % stroke"), "criteria[0].threshold"),
    ("thr_inf", sub("threshold: 0.02", "threshold: 1.0e+999"), "criteria[1].threshold"),
    ("thr_sci_inf", sub("threshold: 0.02", "threshold: 1e999"), "criteria[1].threshold"),
    ("thr_true", sub("threshold: 0.02", "threshold: true"), "criteria[1].threshold"),
    ("thr_text", sub("threshold: 0.02", 'threshold: "0.02"'), "criteria[1].threshold"),
    ("thr_beyond_stroke", sub("threshold: 0.02", "threshold: 5.0"), "criteria[1].threshold"),
    ("thr_pct_on_time", sub("criteria:\n", "criteria:\n  - {name: late, metric: tracking_exceed_time_s, threshold: 4 % stroke, effect: late}\n"),
     "criteria[0].threshold"),
    ("thr_time_beyond_test", sub("criteria:\n", "criteria:\n  - {name: late, metric: tracking_exceed_time_s, threshold: 50, effect: late}\n"),
     "criteria[0].threshold"),
    ("thr_count_negative", sub("criteria:\n", "criteria:\n  - {name: hunt, metric: limit_cycle_reversals, threshold: -1, effect: hunting}\n"),
     "criteria[0].threshold"),
    ("crit_op", sub('op: ">", threshold: 0.02', 'op: "=>", threshold: 0.02'), "criteria[1].op"),
    ("crit_op_list", sub('op: ">", threshold: 0.02', 'op: [">"], threshold: 0.02'), "criteria[1].op"),
    ("crit_severity", sub("effect: offset}", "effect: offset, severity: 11}"), "criteria[1].severity"),
    ("crit_severity_float", sub("effect: offset}", "effect: offset, severity: 4.5}"), "criteria[1].severity"),
    ("crit_string", sub("criteria:\n", "criteria:\n  - just a string\n"), "criteria[0]: must be a mapping"),
    ("crit_metric_list", sub("metric: steady_state_error_m", "metric: [steady_state_error_m]"), "criteria[1].metric"),
    ("crit_abs_text", sub("abs: true", 'abs: "yes"'), "criteria[1].abs"),
    ("crit_dup_name", sub("name: offset", "name: tracking"), "duplicate criterion name"),
    ("crit_effect_empty", sub("effect: offset}", 'effect: ""}'), "criteria[1].effect"),
    ("drift_past_test", sub("end_s: 2.0", "end_s: 100"), "faults.leakage.onset.drift.end_s"),
    ("drift_backwards", sub("start_s: 0.5, end_s: 2.0", "start_s: 2.0, end_s: 0.5"), "faults.leakage.onset.drift"),
    ("drift_nan", sub("end_s: 2.0", "end_s: .nan"), "faults.leakage.onset.drift.end_s"),
    ("drift_text", sub("end_s: 2.0", 'end_s: "2.0"'), "faults.leakage.onset.drift.end_s"),
    ("onset_negative", sub("onset: {time_s: 1.0}", "onset: {time_s: -1}"), "faults.decalibration.onset.time_s"),
    ("onset_past_test", sub("onset: {time_s: 1.0}", "onset: {time_s: 99}"), "faults.decalibration.onset.time_s"),
    ("onset_list", sub("onset: {time_s: 1.0}", "onset: [1.0]"), "faults.decalibration.onset"),
    ("onset_word", sub("onset: {time_s: 1.0}", "onset: later"), "faults.decalibration.onset"),
    ("onset_both", sub("onset: {time_s: 1.0}", "onset: {time_s: 1.0, drift: {start_s: 0, end_s: 1}}"),
     "faults.decalibration.onset"),
    ("onset_dist_past", sub("onset: {time_s: 1.0}", "onset: {time_s: {dist: uniform, low: 0.5, high: 50}}"),
     "faults.decalibration.onset.time_s"),
    ("prob_text", sub("probability: 0.3, severity: 0.8", 'probability: "0.3", severity: 0.8'), "faults.leakage.probability"),
    ("prob_true", sub("probability: 0.3, severity: 0.8", "probability: true, severity: 0.8"), "faults.leakage.probability"),
    ("prob_big", sub("probability: 0.3, severity: 0.8", "probability: 1.5, severity: 0.8"), "faults.leakage.probability"),
    ("prob_nan", sub("probability: 0.3, severity: 0.8", "probability: .nan, severity: 0.8"), "faults.leakage.probability"),
    ("severity_big", sub("severity: 0.8", "severity: 2"), "faults.leakage.severity"),
    ("severity_list", sub("severity: 0.8", "severity: [0.8]"), "faults.leakage.severity"),
    ("severity_sd", sub("severity: {dist: uniform, low: 0.0, high: 1.0}", "severity: {dist: normal, sd: -1}"),
     "faults.decalibration.severity.sd"),
    ("severity_param_text", sub("severity: {dist: uniform, low: 0.0, high: 1.0}", 'severity: {dist: uniform, low: "0", high: 1.0}'),
     "faults.decalibration.severity.low"),
    ("severity_wide", sub("severity: {dist: uniform, low: 0.0, high: 1.0}", "severity: {dist: normal, mean: 0.5, sd: 3}"),
     "faults.decalibration.severity"),
    ("fault_unknown", sub("  decalibration:", "  decalibratoin:"), "unknown fault family"),
    ("fault_scalar", sub("decalibration: {probability: 0.3, severity: {dist: uniform, low: 0.0, high: 1.0}, onset: {time_s: 1.0}}",
                         "decalibration: 0.3"), "faults.decalibration: must be a mapping"),
    ("jam_text", sub("probability: 0.3, severity: 0.8", 'probability: 0.3, jam: "yes", severity: 0.8'), "faults.leakage.jam"),
    ("occurrence_negative", sub("probability: 0.3, severity: 0.8", "probability: 0.3, occurrence_per_hour: -1, severity: 0.8"),
     "faults.leakage.occurrence_per_hour"),
    ("tol_list", sub("{dist: uniform, low: 100, high: 250}", "[uniform, 100, 250]"), "tolerances.friction_coulomb_rod_n"),
    ("tol_dist", sub("{dist: uniform, low: 100, high: 250}", "{dist: gaussian, sd: 1}"), "tolerances.friction_coulomb_rod_n.dist"),
    ("tol_bounds", sub("low: 100, high: 250", "low: 300, high: 250"), "tolerances.friction_coulomb_rod_n"),
    ("tol_range", sub("low: 100, high: 250", "low: 100, high: 250000"), "tolerances.friction_coulomb_rod_n"),
    ("tol_fault", sub("  friction_coulomb_rod_n:", "  fault_leakage_severity:"), "tolerances.fault_leakage_severity"),
    ("tol_inf", sub("low: 100, high: 250", "low: 100, high: .inf"), "tolerances.friction_coulomb_rod_n.high"),
    ("tol_lognormal_huge", sub("{dist: uniform, low: 100, high: 250}", "{dist: lognormal, sigma: 1000}"),
     "tolerances.friction_coulomb_rod_n"),
    ("band_zero", sub("band: 3.5 % stroke", "band: 0 % stroke"), "monitors.position_deviation.band"),
    ("band_number", sub("band: 3.5 % stroke", "band: 0.035"), "monitors.position_deviation.band"),
    ("band_pa_inf", sub("band_pa: 15000", "band_pa: .inf"), "monitors.pressure_band.band_pa"),
    ("band_pa_negative", sub("band_pa: 15000", "band_pa: -1"), "monitors.pressure_band.band_pa"),
    ("delay_past_test", sub("delay_s: 0.3", "delay_s: 100"), "monitors.position_deviation.delay_s"),
    ("delay_text", sub("delay_s: 0.2", 'delay_s: "0.2"'), "monitors.pressure_band.delay_s"),
    ("monitors_list", block("monitors", "monitors: [a]"), "monitors: must be a mapping"),
    ("monitor_unknown", sub("  pressure_band:", "  presure_band:"), "monitors.presure_band"),
    ("name_dotdot", sub("name: hostile", 'name: ".."'), "name: must be a word"),
    ("name_path", sub("name: hostile", 'name: "../evil"'), "name: must be a word"),
    ("name_int", sub("name: hostile", "name: 5"), "name: must be a word"),
    ("name_long", sub("name: hostile", "name: " + "n" * 300), "name: must be a word"),
    ("model_list", sub("model: st_lp", "model: [st_lp]"), "model: must be text"),
    ("model_unknown", sub("model: st_lp", "model: st_pl"), "unknown model"),
    ("description_list", sub("description: a small valid campaign the corpus mutates", "description: [a, b]"),
     "description: must be text"),
    ("output_int", add("output: 5"), "output: must be text"),
    ("include_int", add("include: 5"), "include: must be text"),
    ("include_missing", add("include: nowhere.yaml"), "file not found"),
    ("fmea_mission_nan", sub("mission_time_h: 8760", "mission_time_h: .nan"), "fmea.mission_time_h"),
    ("fmea_mission_negative", sub("mission_time_h: 8760", "mission_time_h: -5"), "fmea.mission_time_h"),
    ("fmea_table_int", sub("mission_time_h: 8760", "mission_time_h: 8760\n  occurrence_table: 5"), "fmea.occurrence_table"),
    ("fmea_item_list", sub("mission_time_h: 8760", "mission_time_h: 8760\n  item: [a]"), "fmea.item"),
    ("fmea_list", sub("fmea:\n  mission_time_h: 8760", "fmea: [8760]"), "fmea: must be a mapping"),
]

# Include files: (case id, include file bytes, fragment); the campaign names them with `include: inc.yaml`.
INCLUDE_CASES = [
    ("inc_non_utf8", b"parameters:\n  supply_pressure_pa: 8.0e+5 # \xe9\n", "not UTF-8"),
    ("inc_dup", b"parameters:\n  supply_pressure_pa: 8.0e+5\n  supply_pressure_pa: 9.0e+5\n", "duplicate key"),
    ("inc_list", b"- 1\n- 2\n", "holds no parameter mapping"),
    ("inc_params_list", b"parameters: [1, 2]\n", "holds no parameter mapping"),
    ("inc_fault", b"parameters:\n  fault_leakage_severity: 1\n", "faults section"),
    ("inc_true", b"parameters:\n  supply_pressure_pa: true\n", "parameters.supply_pressure_pa"),
    ("inc_quoted", b"parameters:\n  supply_pressure_pa: '8e5'\n", "parameters.supply_pressure_pa"),
    ("inc_bomb", BOMB.encode(), "alias"),
    ("inc_deep", b"x: " + b"[" * 5000 + b"]" * 5000 + b"\n", "nested deeper"),
    ("inc_syntax", b"parameters: {supply_pressure_pa: \n", "not valid YAML"),
    ("inc_unknown", b"parameters:\n  bogus_parameter: 1\n", "unknown parameter"),
    ("inc_folder", None, "is a folder"),
    ("inc_device", "/dev/zero", "not a regular file"),
    ("inc_huge", b"# " + b"x" * (17 * 2**20) + b"\n", "larger than any include file"),
]


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    """A finished results folder (2 chunks), the same campaign with another seed, and one naming its own rating table."""
    base = tmp_path_factory.mktemp("hostile")
    (base / "c").mkdir()
    path = base / "c" / "hostile.yaml"
    path.write_text(CAMPAIGN)
    run_campaign(load_campaign(path, output=base / "good"), log=lambda m: None)
    other = base / "c" / "other.yaml"
    other.write_text(CAMPAIGN.replace("seed: 11", "seed: 12"))
    run_campaign(load_campaign(other, output=base / "other"), log=lambda m: None)
    tabled = base / "c" / "tabled.yaml"
    tabled.write_text(CAMPAIGN.replace("mission_time_h: 8760", "mission_time_h: 8760\n  occurrence_table: occ.csv"))
    run_campaign(load_campaign(tabled, output=base / "tabled"), log=lambda m: None)
    return {"campaign": path, "good": base / "good", "other": base / "other", "tabled": base / "tabled"}


def snapshot(folder: Path) -> dict:
    if not folder.exists():
        return {}
    return {p.relative_to(folder).as_posix(): (p.read_bytes() if p.is_file() else None) for p in sorted(folder.rglob("*"))}


def answered(capsys, rc, *fragments):
    """The promise: exit 2, one line on stderr naming what is wrong, no traceback."""
    err = capsys.readouterr().err
    assert "Traceback" not in err, err
    lines = err.strip().splitlines()
    assert rc == 2, f"exit {rc} (silent acceptance?): {err}"
    assert len(lines) == 1, err
    for f in fragments:
        assert f in lines[0], f"{f!r} not in: {lines[0]}"
    return lines[0]


COUNT = {"n": 0}


@pytest.fixture(autouse=True)
def _count():
    COUNT["n"] += 1
    yield


@pytest.mark.parametrize("command", ["run", "validate"])
@pytest.mark.parametrize("case,mutate,fragment", CAMPAIGN_CASES, ids=[c[0] for c in CAMPAIGN_CASES])
def test_campaign(tmp_path, capsys, command, case, mutate, fragment):
    text = mutate(CAMPAIGN)
    path = tmp_path / "campaign.yaml"
    path.write_bytes(text if isinstance(text, bytes) else text.encode("utf-8"))
    out = tmp_path / "out"
    argv = [command, str(path), "--out", str(out)]
    answered(capsys, sims_main(argv), str(path) if case != "samples_cli" else "", fragment)
    assert not out.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["campaign.yaml"]


@pytest.mark.parametrize("case,data,fragment", INCLUDE_CASES, ids=[c[0] for c in INCLUDE_CASES])
def test_include(tmp_path, capsys, case, data, fragment):
    inc = tmp_path / "inc.yaml"
    if data is None:
        inc.mkdir()
    elif isinstance(data, str):
        inc = Path(data)
    else:
        inc.write_bytes(data)
    path = tmp_path / "campaign.yaml"
    path.write_text(CAMPAIGN + f"include: {inc}\n")
    out = tmp_path / "out"
    answered(capsys, sims_main(["run", str(path), "--out", str(out)]), str(inc), fragment)
    assert not out.exists()


CLI_RUN_CASES = [
    (["--samples", "0"], "--samples"),
    (["--samples", "-3"], "--samples"),
    (["--samples", "1000000000000"], "--max-disk-gb"),
    (["--samples", "abc"], "--samples"),
    (["--max-memory-gb", "-1"], "--max-memory-gb"),
    (["--max-disk-gb", "nan"], "--max-disk-gb"),
    (["--workers", "x"], "--workers"),
    (["--bogus"], "--bogus"),
]


@pytest.mark.parametrize("extra,fragment", CLI_RUN_CASES, ids=[" ".join(c[0]) for c in CLI_RUN_CASES])
def test_run_flags(tmp_path, capsys, extra, fragment):
    path = tmp_path / "campaign.yaml"
    path.write_text(CAMPAIGN)
    out = tmp_path / "out"
    answered(capsys, sims_main(["run", str(path), "--out", str(out), *extra]), fragment)
    assert not out.exists()


def test_run_out_is_a_file_and_campaign_is_a_folder(tmp_path, capsys):
    path = tmp_path / "campaign.yaml"
    path.write_text(CAMPAIGN)
    target = tmp_path / "file"
    target.write_text("x")
    answered(capsys, sims_main(["run", str(path), "--out", str(target)]), str(target), "not writable")
    assert target.read_text() == "x"
    answered(capsys, sims_main(["run", str(tmp_path), "--out", str(tmp_path / "o")]), str(tmp_path), "is a folder")
    answered(capsys, sims_main(["validate", str(tmp_path / "none.yaml")]), "none.yaml", "cannot read")
    under_file = target / "sub"
    answered(capsys, sims_main(["run", str(path), "--out", str(under_file)]), "not writable")


SIM_CASES = [
    (["--dt", "0"], "--dt"), (["--dt", "nan"], "--dt"), (["--dt", "-1e-4"], "--dt"), (["--dt", "1"], "--dt"),
    (["--dt", "inf"], "--dt"), (["--duration", "inf"], "--duration"), (["--duration", "nan"], "--duration"),
    (["--duration", "0"], "--duration"), (["--duration", "-2"], "--duration"), (["--duration", "1e7"], "--duration"),
    (["--sample-rate", "nan"], "--sample-rate"), (["--sample-rate", "0"], "--sample-rate"),
    (["--sample-rate", "-5"], "--sample-rate"), (["--rtol", "0"], "--rtol"), (["--rtol", "0.5"], "--rtol"), (["--atol", "-1"], "--atol"),
    (["--solver", "reference", "--rtol", "1e-6"], "--solver reference"), (["--solver", "radau"], "--solver"),
    (["--dt", "1e-9"], "--max-memory-gb"), (["--dt", "1e-6", "--duration", "3000", "--sample-rate", "1e6"], "--max-memory-gb"),
    (["--set", "bogus=1"], "--set bogus"), (["--set", "supply_pressure_pa"], "--set supply_pressure_pa"),
    (["--set", "supply_pressure_pa=abc"], "--set supply_pressure_pa"), (["--set", "supply_pressure_pa=nan"], "--set supply_pressure_pa"),
    (["--set", "supply_pressure_pa=-1"], "--set supply_pressure_pa"), (["--profile", "stpe"], "--profile"),
    (["--max-memory-gb", "0"], "--max-memory-gb"), (["--from-hopsan", "x.csv"], "--from-hopsan"),
]


@pytest.mark.parametrize("extra,fragment", SIM_CASES, ids=[" ".join(c[0]) for c in SIM_CASES])
def test_simulate_flags(tmp_path, capsys, extra, fragment):
    out = tmp_path / "trace.csv"
    answered(capsys, sims_main(["simulate", "st_lp", "--out", str(out), *extra]), fragment)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("target,fragment", [("folder", "is a folder"), ("nodir/t.csv", "does not exist"),
                                             ("t.txt", "must end in"), ("file/t.csv", "is a file"), ("t", "must end in")])
def test_simulate_out(tmp_path, capsys, target, fragment):
    (tmp_path / "folder").mkdir()
    (tmp_path / "file").write_text("x")
    before = snapshot(tmp_path)
    answered(capsys, sims_main(["simulate", "st_lp", "--duration", "0.5", "--out", str(tmp_path / target)]), "--out", fragment)
    assert snapshot(tmp_path) == before


HOPSAN_CASES = [
    ("non_utf8", b"component,component_type,parameter,value\n\xff,x,y,1\n", "not UTF-8"),
    ("short_row", b"component,component_type,parameter,value\nx,y,z\n", "row 2"),
    ("no_columns", b"a,b\n1,2\n", "not a Hopsan parameter table"),
    ("empty", b"", "not a Hopsan parameter table"),
    ("nul", b"component,component_type,parameter,value\n\x00,x,y,1\n", "NUL"),
]


@pytest.mark.parametrize("case,data,fragment", HOPSAN_CASES, ids=[c[0] for c in HOPSAN_CASES])
def test_hopsan_table(tmp_path, capsys, case, data, fragment):
    table = tmp_path / "servo.params.csv"
    table.write_bytes(data)
    out = tmp_path / "t.csv"
    answered(capsys, sims_main(["simulate", "servo", "--from-hopsan", str(table), "--out", str(out)]), "servo.params.csv",
             fragment)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["servo.params.csv"]


def test_simulate_unknown_model(tmp_path, capsys):
    answered(capsys, sims_main(["simulate", "st_pl", "--out", str(tmp_path / "t.csv")]), "unknown model 'st_pl'")
    assert list(tmp_path.iterdir()) == []


# ---- traces for `sims diagnose` ----

def trace_text(n=2000, sep=",", time_scale=1.0, pos_scale=1.0) -> str:
    t = np.arange(n) * 5e-4
    cmd = 4.0 + 16.0 * (0.3 + 0.2 * np.clip(t - 0.3, 0, 0.5))
    pos = 0.05 * (cmd - 4.0) / 16.0
    frame = pd.DataFrame({"time_s": t * time_scale, "command_ma": cmd, "position_m": pos * pos_scale})
    return frame.to_csv(index=False, sep=sep, float_format="%.9g")


def mutate_rows(fn):
    def f():
        lines = trace_text().splitlines()
        fn(lines)
        return "\n".join(lines) + "\n"
    return f


def col(name):
    return ["time_s", "command_ma", "position_m"].index(name)


def set_cell(row, name, value):
    def f(lines):
        cells = lines[row - 1].split(",")
        cells[col(name)] = value
        lines[row - 1] = ",".join(cells)
    return f


TRACE_CASES = [
    ("non_utf8", lambda: trace_text().encode().replace(b"time_s", b"time_\xb5s", 1), "not UTF-8"),
    ("nul", lambda: trace_text().replace("\n", "\n\x00", 1), "NUL"),
    ("semicolon", lambda: trace_text(sep=";"), "separated by ';'"),
    ("tabs", lambda: trace_text(sep="\t"), "separated by tabs"),
    ("no_time", lambda: trace_text().replace("time_s", "t", 1), "'time_s'"),
    ("no_position", lambda: trace_text().replace("position_m", "pos", 1), "'position_m'"),
    ("no_command", lambda: trace_text().replace("command_ma", "cmd", 1), "command"),
    ("text_cell", mutate_rows(set_cell(50, "position_m", "abc")), "row 50"),
    ("nan_time", mutate_rows(set_cell(60, "time_s", "nan")), "column 'time_s', row 60"),
    ("inf_command", mutate_rows(set_cell(70, "command_ma", "inf")), "column 'command_ma', row 70"),
    ("time_backwards", mutate_rows(set_cell(80, "time_s", "0.0")), "column 'time_s'"),
    ("time_in_ms", lambda: trace_text(time_scale=1000.0), "time in ms"),
    ("position_in_mm", lambda: trace_text(pos_scale=1000.0), "position in mm"),
    ("position_in_um", lambda: trace_text(pos_scale=1e6), "position in mm"),
    ("command_30mA", mutate_rows(set_cell(90, "command_ma", "30")), "column 'command_ma', row 90"),
    ("few_samples", lambda: trace_text(n=50), "fewer than"),
    ("empty", lambda: "", "cannot be read as CSV"),
    ("header_only", lambda: "time_s,command_ma,position_m\n", "fewer than"),
    ("dup_column", lambda: trace_text().replace("command_ma,position_m", "position_m,position_m", 1), "more than once"),
    ("ragged", lambda: trace_text().replace("\n", "\n1,2,3,4,5,6\n", 3), "row 3"),
    ("binary_junk", lambda: bytes(range(256)) * 10, "not UTF-8"),
]


@pytest.mark.parametrize("case,make,fragment", TRACE_CASES, ids=[c[0] for c in TRACE_CASES])
def test_diagnose_trace(tmp_path, capsys, case, make, fragment):
    data = make()
    f = tmp_path / "test.csv"
    f.write_bytes(data if isinstance(data, bytes) else data.encode())
    out = tmp_path / "out"
    answered(capsys, sims_main(["diagnose", "--data", str(f), "--out", str(out)]), "test.csv", fragment)
    assert not out.exists()


SIDECAR_CASES = [
    ("non_utf8", b"model: st_lp # \xff\n", "not UTF-8"),
    ("dup", b"model: st_lp\nmodel: eha\n", "model: duplicate key"),
    ("list", b"- 1\n", "must be a mapping"),
    ("bomb", BOMB.encode(), "alias"),
    ("deep", b"x: " + b"{a: " * 50 + b"1" + b"}" * 50 + b"\n", "nested deeper"),
    ("known_true", b"known: {stroke_m: true}\n", "known.stroke_m"),
    ("known_list", b"known: [1]\n", "known"),
    ("syntax", b"model: [st_lp\n", "not valid YAML"),
]


@pytest.mark.parametrize("case,data,fragment", SIDECAR_CASES, ids=[c[0] for c in SIDECAR_CASES])
def test_diagnose_sidecar(tmp_path, capsys, case, data, fragment):
    f = tmp_path / "test.csv"
    f.write_text(trace_text())
    (tmp_path / "test.csv.meta.yaml").write_bytes(data)
    out = tmp_path / "out"
    answered(capsys, sims_main(["diagnose", "--data", str(f), "--out", str(out)]), "test.csv.meta.yaml", fragment)
    assert not out.exists()


def test_diagnose_other_inputs(tmp_path, capsys):
    good = tmp_path / "good.csv"
    good.write_text(trace_text())
    (tmp_path / "junk.parquet").write_text("not parquet")
    (tmp_path / "afile").write_text("x")
    cases = [
        (["--data", str(tmp_path / "junk.parquet")], "junk.parquet"),
        (["--data", str(tmp_path / "missing.csv")], "missing.csv"),
        (["--data", str(tmp_path)], "is a folder"),
        (["--data", str(good), "--dt", "0"], "--dt"),
        (["--data", str(good), "--dt", "nan"], "--dt"),
        (["--data", str(good), "--out", str(tmp_path / "afile")], "is a file"),
        (["--data", str(good), "--out", str(tmp_path / "nodir" / "sub")], "does not exist"),
        (["--data", str(good), "--holdout", str(good)], "--holdout"),
        (["--data", str(good), "--model", "st_pl"], "unknown model"),
        (["--model", "eha", "--data", str(tmp_path / "mm.csv")], "position in mm"),
        (["--model", "eha", "--data", str(tmp_path / "ms.csv")], "time in ms"),
        (["--data", str(good), "--starts", "3"], "chooses its own starts"),
        (["--model", "eha", "--data", str(tmp_path / "mm.csv"), "--starts", "0"], "--starts"),
        (["--model", "eha", "--data", str(tmp_path / "mm.csv"), "--starts", "five"], "--starts"),
    ]
    t = np.arange(4000) * 5e-4
    ref = 0.02 + 0.01 * np.clip(t - 1.0, 0, 0.5)
    eha = pd.DataFrame({"time_s": t, "reference_m": ref, "position_m": ref * 1000, "p1_pa": 1e6, "p2_pa": 1e6})
    eha.to_csv(tmp_path / "mm.csv", index=False)
    eha.assign(position_m=ref, time_s=t * 1000).to_csv(tmp_path / "ms.csv", index=False)
    for extra, fragment in cases:
        before = snapshot(tmp_path)
        answered(capsys, sims_main(["diagnose", *extra]), fragment)
        assert snapshot(tmp_path) == before, extra
        COUNT["n"] += 1


# ---- damaged results folders: `sims summary` and `fmea report` ----

def _manifest(folder):
    return folder / "_manifest.json"


def damage_manifest(data):
    return lambda folder, res: _manifest(folder).write_bytes(data)


def edit_manifest(fn):
    def f(folder, res):
        import json
        m = json.loads(_manifest(folder).read_text())
        fn(m)
        _manifest(folder).write_text(json.dumps(m))
    return f


def truncate(folder, res):
    f = folder / "chunk-000001.parquet"
    f.write_bytes(f.read_bytes()[:100])


def flip(folder, res):
    f = folder / "chunk-000000.parquet"
    b = bytearray(f.read_bytes())
    b[64] ^= 0xFF
    f.write_bytes(bytes(b))


FOLDER_CASES = [
    ("manifest_non_utf8", damage_manifest(b'{"a": "\xff"}'), "not UTF-8"),
    ("manifest_not_json", damage_manifest(b"{not json"), "not valid JSON"),
    ("manifest_list", damage_manifest(b"[1, 2, 3]"), "must be a JSON object"),
    ("manifest_empty", damage_manifest(b""), "not valid JSON"),
    ("manifest_dup", damage_manifest(b'{"samples": 1, "samples": 2}'), "duplicate key"),
    ("manifest_deep", damage_manifest(b"[" * 100000 + b"]" * 100000), "nested deeper"),
    ("manifest_no_hash", edit_manifest(lambda m: m.pop("campaign_hash")), "campaign_hash"),
    ("manifest_samples_text", edit_manifest(lambda m: m.update(samples="40")), "samples"),
    ("manifest_samples_bool", edit_manifest(lambda m: m.update(samples=True)), "samples"),
    ("manifest_chunks_list", edit_manifest(lambda m: m.update(chunks=[1])), "chunks"),
    ("manifest_chunk_key", edit_manifest(lambda m: m["chunks"].update({"abc": {"file": "x", "rows": 1}})), "chunks.abc"),
    ("manifest_chunk_path", edit_manifest(lambda m: m["chunks"]["0"].update(file="../../etc/passwd")), "chunks.0"),
    ("manifest_chunk_rows", edit_manifest(lambda m: m["chunks"]["0"].update(rows="20")), "chunks.0.rows"),
    ("manifest_chunk_rows_lie", edit_manifest(lambda m: m["chunks"]["0"].update(rows=999)), "the manifest recorded 999"),
    ("manifest_chunk_size", edit_manifest(lambda m: m["chunks"]["0"].update(bytes=5)), "chunk-000000.parquet"),
    ("manifest_other_hash", edit_manifest(lambda m: m.update(campaign_hash="0123456789abcdef")), "chunk-000000.parquet"),
    ("manifest_missing", lambda folder, res: _manifest(folder).unlink(), "_manifest.json missing"),
    ("manifest_folder", lambda folder, res: (_manifest(folder).unlink(), _manifest(folder).mkdir()), "_manifest.json"),
    ("chunk_truncated", truncate, "chunk-000001.parquet"),
    ("chunk_flipped", flip, "chunk-000000.parquet"),
    ("chunk_deleted", lambda folder, res: (folder / "chunk-000001.parquet").unlink(), "chunk-000001.parquet"),
    ("chunk_foreign", lambda folder, res: shutil.copy(res["other"] / "chunk-000001.parquet", folder / "chunk-000001.parquet"),
     "chunk-000001.parquet"),
    ("chunk_copy", lambda folder, res: shutil.copy(folder / "chunk-000000.parquet", folder / "chunk-000001.parquet"),
     "chunk-000001.parquet"),
    ("foreign_parquet", lambda folder, res: pd.DataFrame({"x": [1]}).to_parquet(folder / "extra.parquet"), "extra.parquet"),
    ("chunk_folder", lambda folder, res: ((folder / "chunk-000001.parquet").unlink(), (folder / "chunk-000001.parquet").mkdir()),
     "chunk-000001.parquet"),
]


@pytest.mark.parametrize("tool", ["summary", "report"])
@pytest.mark.parametrize("case,damage,fragment", FOLDER_CASES, ids=[c[0] for c in FOLDER_CASES])
def test_damaged_folder(results, tmp_path, capsys, tool, case, damage, fragment):
    folder = tmp_path / "r"
    shutil.copytree(results["good"], folder)
    damage(folder, results)
    before = snapshot(folder)
    rc = sims_main(["summary", str(folder)]) if tool == "summary" else fmea_main(["report", str(folder)])
    answered(capsys, rc, fragment)
    assert snapshot(folder) == before


RUN_INTO_CASES = [
    ("manifest_folder", lambda f: f.joinpath("_manifest.json").mkdir(), "_manifest.json"),
    ("campaign_folder", lambda f: f.joinpath("_campaign.yaml").mkdir(), "_campaign.yaml"),
    ("foreign_parquet", lambda f: pd.DataFrame({"x": [1]}).to_parquet(f / "data.parquet"), "data.parquet"),
    ("odd_chunk_name", lambda f: pd.DataFrame({"x": [1]}).to_parquet(f / "chunk-1.parquet"), "chunk-1.parquet"),
    ("chunk_is_folder", lambda f: f.joinpath("chunk-000001.parquet").mkdir(), "chunk-000001.parquet: not a file"),
    ("junk_chunk", lambda f: f.joinpath("chunk-000009.parquet").write_text("x"), "chunk-000009.parquet"),
    ("other_manifest", lambda f: f.joinpath("_manifest.json").write_text(
        '{"campaign_hash": "0000000000000000", "samples": 40, "chunk_size": 20, "chunks": {}}'), "different campaign"),
]


@pytest.mark.parametrize("case,prepare,fragment", RUN_INTO_CASES, ids=[c[0] for c in RUN_INTO_CASES])
def test_run_into_a_folder_that_is_not_its_own(tmp_path, capsys, case, prepare, fragment):
    path = tmp_path / "campaign.yaml"
    path.write_text(CAMPAIGN)
    out = tmp_path / "out"
    out.mkdir()
    prepare(out)
    before = snapshot(out)
    answered(capsys, sims_main(["run", str(path), "--out", str(out)]), fragment)
    assert snapshot(out) == before


@pytest.mark.parametrize("tool", ["summary", "report"])
def test_not_a_results_folder(tmp_path, capsys, tool):
    f = tmp_path / "file"
    f.write_text("x")
    for target, fragment in ((tmp_path / "missing", "not a folder"), (f, "not a folder"), (tmp_path, "_manifest.json missing")):
        before = snapshot(tmp_path)
        rc = sims_main(["summary", str(target)]) if tool == "summary" else fmea_main(["report", str(target)])
        answered(capsys, rc, str(target), fragment)
        assert snapshot(tmp_path) == before
        COUNT["n"] += 1


def test_report_flags(results, tmp_path, capsys):
    folder = tmp_path / "r"
    shutil.copytree(results["good"], folder)
    (tmp_path / "afile").write_text("x")
    for extra, fragment in ((["--format", "pdf"], "--format"), (["--format", ","], "--format"),
                            (["--out", str(tmp_path / "afile")], "is a file"), (["--bogus"], "--bogus")):
        before = snapshot(tmp_path)
        answered(capsys, fmea_main(["report", str(folder), *extra]), fragment)
        assert snapshot(tmp_path) == before
        COUNT["n"] += 1


# ---- rating tables named by the campaign (fmea.occurrence_table) ----

GOOD_TABLE = (Path(__file__).resolve().parents[1] / "fmea" / "tables" / "occurrence_aiag_fmea4.csv").read_text()


def table_rows(fn):
    def f():
        lines = GOOD_TABLE.splitlines()
        body = [i for i, ln in enumerate(lines) if ln.strip() and not ln.lstrip().startswith("#")]
        fn(lines, body)
        return "\n".join(lines) + "\n"
    return f


def _cell(lines, i, column, value):
    header = next(ln for ln in lines if ln.strip() and not ln.startswith("#")).split(",")
    cells = lines[i].split(",")
    cells[[h.strip() for h in header].index(column)] = value
    lines[i] = ",".join(cells)


TABLE_CASES = [
    ("non_utf8", lambda: GOOD_TABLE.encode() + b"# \xff\n", "not UTF-8"),
    ("nul", lambda: GOOD_TABLE + "\x00\n", "NUL"),
    ("no_rating", table_rows(lambda lines, body: lines.__setitem__(body[0], lines[body[0]].replace("rating", "score"))),
     "missing column 'rating'"),
    ("rating_text", table_rows(lambda lines, body: _cell(lines, body[1], "rating", "high")), "rating"),
    ("rating_11", table_rows(lambda lines, body: _cell(lines, body[1], "rating", "11")), "rating"),
    ("p_nan", table_rows(lambda lines, body: _cell(lines, body[2], "p_high", "nan")), "p_high"),
    ("gap", table_rows(lambda lines, body: _cell(lines, body[2], "p_high", "0.0")), "p_"),
    ("empty", lambda: "", "rating"),
    ("dup_column", table_rows(lambda lines, body: lines.__setitem__(body[0], lines[body[0]] + ",rating")), "more than once"),
    ("folder", None, "is a folder"),
]


@pytest.mark.parametrize("case,make,fragment", TABLE_CASES, ids=[c[0] for c in TABLE_CASES])
def test_rating_table(results, tmp_path, capsys, case, make, fragment):
    folder = tmp_path / "r"
    shutil.copytree(results["tabled"], folder)
    table = folder / "occ.csv"
    if make is None:
        table.mkdir()
    else:
        data = make()
        table.write_bytes(data if isinstance(data, bytes) else data.encode())
    before = snapshot(folder)
    answered(capsys, fmea_main(["report", str(folder)]), "occ.csv", fragment)
    assert snapshot(folder) == before


# ---- a handful as real processes: exit status and stderr as a shell sees them ----

@pytest.mark.parametrize("case", ["alias_bomb", "deep_20000", "non_utf8", "tol_lognormal_huge", "ramp_nan"])
def test_subprocess(tmp_path, case):
    mutate = {c[0]: c[1] for c in CAMPAIGN_CASES}[case]
    text = mutate(CAMPAIGN)
    path = tmp_path / "campaign.yaml"
    path.write_bytes(text if isinstance(text, bytes) else text.encode())
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[1]))
    proc = subprocess.run([sys.executable, "-m", "sims.cli", "run", str(path), "--out", str(tmp_path / "o")],
                          capture_output=True, text=True, env=env, timeout=120)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and str(path) in proc.stderr
    assert not (tmp_path / "o").exists()


def test_corpus_size():
    """The corpus holds at least 150 distinct hostile inputs (every case above is one; the subprocess re-runs are not counted)."""
    n = (2 * len(CAMPAIGN_CASES) + len(INCLUDE_CASES) + len(CLI_RUN_CASES) + 4 + len(SIM_CASES) + 5 + 1
         + len(TRACE_CASES) + len(SIDECAR_CASES) + 11 + 2 * len(FOLDER_CASES) + 6 + 4 + len(TABLE_CASES) + len(HOPSAN_CASES)
         + len(RUN_INTO_CASES))
    print(f"hostile corpus: {n} inputs")
    assert n >= 150
