"""Rare-event campaigns (sims/campaign/rare.py): mapping to standard normals, the stored weighted variants,
replayed resume, agreement with crude Monte Carlo on the actuator, ``sims summary``, bad input."""
from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys

import numpy as np
import pytest
from conftest import kill_mid_run

import sims.campaign.rare as campaign_rare
from sims.campaign.run import run_campaign
from sims.campaign.schema import load_campaign
from sims.cli import main
from sims.models import get_model
from sims.results import load, summary_table

# Not closed (above 5 % of stroke) at the end of a trip test cut 0.126 s after the trip: about 4 % (0.133 s before issue 16's friction and flow forces, 0.138 s before the secondary oil came from the primary header)
# under these tolerances, so the test can afford a crude reference.
RARE = """
name: {name}
model: st_lp
profile: {{name: trip, settings: {{level: 0.8, settle_s: 0.3, dump_s: 0.05, after_s: 0.126}}}}
seed: 5
{sampling}
tolerances:
  closing_spring_preload_n: {{dist: normal, sd: 0.05, relative: true}}
  friction_coulomb_rod_n: {{dist: lognormal, sigma: 0.3, relative: true}}
  guide_mass_kg: {{dist: normal, sd: 0.05, relative: true}}
criteria:
  - {{name: slow_trip, metric: final_position_m, op: ">", threshold: 5 % stroke, effect: "closure too slow"}}
  - {{name: hunting, metric: limit_cycle_reversals, op: ">", threshold: 3, effect: "hunting"}}
  - {{name: late, metric: trip_closure_time_s, op: ">", threshold: 0.14, effect: "late"}}
"""
SUBSET = "sampling: {method: subset, criterion: slow_trip, target_cov: 0.2, max_variants: 20000, samples_per_level: 200}"


def write(tmp_path, name="rare", sampling=SUBSET):
    path = tmp_path / f"{name}.yaml"
    path.write_text(RARE.format(name=name, sampling=sampling))
    return path


@pytest.fixture(scope="module")
def subset_run(tmp_path_factory):
    tmp_path = tmp_path_factory.mktemp("rare")
    c = load_campaign(write(tmp_path), output=tmp_path / "out")
    manifest = run_campaign(c, log=lambda msg: None)
    return c, manifest, load(c.output)


def test_every_variant_is_stored_with_level_and_weight(subset_run):
    c, manifest, frame = subset_run
    result = manifest["rare"]["result"]
    assert len(frame) == result["variants"] == frame["variant"].max() + 1
    assert frame["level"].min() == 0 and frame["level"].max() >= 1
    assert campaign_rare.weighted_probability(frame) == pytest.approx(result["probability"], rel=1e-12)
    assert frame["weight"].sum() == pytest.approx(1.0, rel=1e-12)  # subset weights: masses of a partition
    assert result["runs"] >= 10 and result["cov"] <= 0.2 * 1.3


def test_standard_normals_map_through_the_inverse_cdfs_and_margin_is_signed(subset_run):
    c, _, frame = subset_run
    table = get_model("st_lp").table
    nominal = {name: table.by_name[name].default for name in ("closing_spring_preload_n", "friction_coulomb_rod_n",
                                                              "guide_mass_kg", "stroke_m")}
    z = frame["normal_tolerance_friction_coulomb_rod_n"].to_numpy()
    # lognormal relative tolerance: x = nominal exp(sigma Phi^-1(Phi(z))) = nominal exp(0.3 z)
    np.testing.assert_allclose(frame["param_friction_coulomb_rod_n"], nominal["friction_coulomb_rod_n"] * np.exp(0.3 * z),
                               rtol=1e-9)
    np.testing.assert_allclose(frame["param_closing_spring_preload_n"],
                               nominal["closing_spring_preload_n"]
                               * (1 + 0.05 * frame["normal_tolerance_closing_spring_preload_n"]),
                               rtol=1e-9)
    ok = frame["status"] == "ok"
    np.testing.assert_allclose(frame.loc[ok, "margin"], 0.05 * nominal["stroke_m"] - frame.loc[ok, "metric_final_position_m"],
                               rtol=0, atol=1e-15)
    assert (frame.loc[ok, "fail_slow_trip"].astype(bool) == (frame.loc[ok, "margin"] < 0)).all()


@pytest.fixture(scope="module")
def crude_reference(tmp_path_factory):
    """The same inputs as an ordinary crude Monte Carlo campaign: P(slow_trip) with its Wilson interval."""
    tmp_path = tmp_path_factory.mktemp("crude")
    crude = load_campaign(write(tmp_path, "crude", "sampling: random\nsamples: 6000\nchunk_size: 3000"), output=tmp_path / "out")
    run_campaign(crude, log=lambda msg: None)
    row = summary_table(load(crude.output)).query("group == 'all variants' and criterion == 'slow_trip'").iloc[0]
    assert 0.01 < row.probability < 0.1  # the regime these tests were set up for
    return row


def test_subset_agrees_with_crude_monte_carlo_on_the_actuator(subset_run, crude_reference):
    result = subset_run[1]["rare"]["result"]
    low, high = result["interval"]
    assert low <= crude_reference.ci_high and crude_reference.ci_low <= high, (result, crude_reference)


def test_importance_sampling_campaign_agrees_with_crude_monte_carlo(tmp_path, crude_reference):
    sampling = "sampling: {method: is, criterion: slow_trip, target_cov: 0.1, max_variants: 20000}"
    c = load_campaign(write(tmp_path, "is", sampling), output=tmp_path / "out")
    result = run_campaign(c, log=lambda msg: None)["rare"]["result"]
    low, high = result["interval"]
    assert low <= crude_reference.ci_high and crude_reference.ci_low <= high, (result, crude_reference)
    frame = load(c.output)
    assert campaign_rare.weighted_probability(frame) == pytest.approx(result["probability"], rel=1e-12)
    assert result["cov"] <= 0.1 * 1.3 and result["variants"] < 6000


def killed_after_batch_30(c, copy):
    """A copy of the finished run's folder as if killed after batch 30: the manifest lists batches 0..30 only,
    no result yet. Returns the folder and that manifest."""
    shutil.copytree(c.output, copy)
    partial = json.loads((copy / "_manifest.json").read_text())
    partial["chunks"] = {k: v for k, v in partial["chunks"].items() if int(k) <= 30}
    partial["complete"], partial["rare"]["result"] = False, None
    (copy / "_manifest.json").write_text(json.dumps(partial))
    return copy, partial


def test_resume_replays_the_batches_on_disk(subset_run, tmp_path, monkeypatch):
    c, manifest, frame = subset_run
    copy, partial = killed_after_batch_30(c, tmp_path / "copy")
    simulated = []
    real = campaign_rare.evaluate_variants
    monkeypatch.setattr(campaign_rare, "evaluate_variants", lambda c, p, cols: simulated.append(p.shape[1]) or real(c, p, cols))
    resumed = run_campaign(load_campaign(c.file, output=copy), log=lambda msg: None)
    assert resumed["rare"]["result"] == manifest["rare"]["result"]
    replayed_rows = sum(v["rows"] for k, v in partial["chunks"].items())
    assert sum(simulated) == manifest["rare"]["result"]["variants"] - replayed_rows
    assert load(copy)["weight"].tolist() == frame["weight"].tolist()


def test_sigkill_and_rerun_equals_the_uninterrupted_run(subset_run, tmp_path):
    c, manifest, frame = subset_run
    killed = tmp_path / "killed"
    cmd = [sys.executable, "-m", "sims.cli", "run", c.file, "--out", str(killed)]
    n_before = kill_mid_run(cmd, killed, 20, poll_s=0.02)
    assert 20 <= n_before < len(manifest["chunks"]), "the run must be killed mid-way for this test to mean anything"
    assert subprocess.run(cmd, capture_output=True).returncode == 0
    resumed = json.loads((killed / "_manifest.json").read_text())
    assert resumed["rare"]["result"] == manifest["rare"]["result"]
    again = load(killed)
    assert again["variant"].is_unique and again[["margin", "weight", "level"]].equals(frame[["margin", "weight", "level"]])
    assert not list(killed.glob(".*tmp*"))


def test_summary_prints_probability_cov_interval_and_variants(subset_run, capsys):
    c, manifest, _ = subset_run
    assert main(["summary", str(c.output)]) == 0
    out = capsys.readouterr().out
    r = manifest["rare"]["result"]
    line = next(x for x in out.splitlines() if x.startswith("slow_trip"))
    numbers = re.findall(r"[-+0-9.e,]+", line)
    assert float(numbers[0]) == pytest.approx(r["probability"], rel=1e-3)
    assert float(numbers[1]) == pytest.approx(r["cov"], abs=5e-4)
    assert f"[{r['interval'][0]:.3e}, {r['interval'][1]:.3e}]" in line
    assert f"{r['variants']:,}" in line


SUBSET_TO = "sampling: {method: subset, criterion: slow_trip, "


@pytest.mark.parametrize("sampling, message", [
    ("sampling: {method: subset, criterion: hunting, max_variants: 20000}", "limit_cycle_reversals, a count"),
    ("sampling: {method: subset, criterion: late, max_variants: 20000}", "an event time"),
    ("sampling: {method: subset, criterion: slow, max_variants: 20000}", "unknown criterion 'slow' (did you mean 'slow_trip'?)"),
    (SUBSET_TO + "max_variants: 500}", "sampling.max_variants: 500 is below one level"),
    (SUBSET_TO + "max_variants: 5000}", "sampling.max_variants: 5,000 is below the 10 subset runs"),
    (SUBSET_TO + "max_variants: 50000, target_cov: 0.01}", "sampling.target_cov: 0.01 is below"),
    ("sampling: {method: mc, criterion: slow_trip, max_variants: 5000}", "sampling.method: must be one of subset, is"),
    (SUBSET_TO + "max_variants: 5000}\nsamples: 100", "samples: a rare-event campaign's budget"),
    ("sampling: {method: subset, criterion: slow_trip}", "sampling: missing required key 'max_variants'"),
])
def test_bad_rare_campaign_is_one_line_exit_2(tmp_path, capsys, sampling, message):
    path = write(tmp_path, "bad", sampling)
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err and str(path) in err, err
    assert not (tmp_path / "out").exists()


def test_fmea_report_reads_weighted_variants(subset_run):
    from fmea.report import build_report
    c, manifest, _ = subset_run
    (row,) = build_report(c.output, make_figures=False).rows
    assert row["row_key"] == "all/slow_trip" and row["_p_effect"] == manifest["rare"]["result"]["probability"]
    assert "subset simulation" in row["evidence_basis"]


def test_rare_campaign_on_dask_resumes_and_equals_the_run_in_process(subset_run, tmp_path):
    """Killed after batch 30, resumed on a local Dask cluster of 2 workers (each later batch cut into one slice
    per worker): the estimate and every stored margin, level and weight are those of the run in process."""
    from sims.campaign.chunks import chunk_file
    from sims.campaign.distributed import run_campaign_dask
    c, manifest, frame = subset_run
    copy, _partial = killed_after_batch_30(c, tmp_path / "dask")
    for k in range(31, len(manifest["chunks"])):  # as if never written
        (copy / chunk_file(k)).unlink(missing_ok=True)
    resumed = run_campaign_dask(load_campaign(c.file, output=copy), workers=2, log=lambda msg: None)
    assert resumed["rare"]["result"] == manifest["rare"]["result"]
    again = load(copy)
    assert again[["variant", "margin", "weight", "level"]].equals(frame[["variant", "margin", "weight", "level"]])
