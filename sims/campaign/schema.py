"""The campaign file: one strict schema, every error names the file and the key path.

A complete example is in README.md ("Campaign files"); the shipped campaigns
are in campaigns/. All keys are checked: unknown keys are errors (with the
closest valid name suggested), so a typo can never silently fall back to a
default.

A campaign runs one ``profile:`` or a test programme (``tests:``, each a profile with its own
duration, solver and monitors; criteria then name their ``test:``): both become ``Campaign.tests``,
a list of ``BenchTest`` (docs/campaigns.md, "Test programmes").
"""
from __future__ import annotations

import datetime
import difflib
import hashlib
import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml
from scipy import stats

from ..models import get_model
from ..core.solver import Solver
from ..faults import FAMILIES
from ..parameters import InputError
from ..strict import load_yaml, read_text, type_name

DISTRIBUTIONS = ("normal", "truncnormal", "uniform", "lognormal", "triangular")
SAMPLINGS = ("random", "lhs", "sobol")
OPERATORS = {">": np.greater, ">=": np.greater_equal, "<": np.less, "<=": np.less_equal}
U_CLIP = 1e-9  # uniforms are kept in [U_CLIP, 1 - U_CLIP]; ranges are checked at these quantiles


class _Where:
    """A key path inside a campaign file, for error messages."""

    def __init__(self, file: str, path: str = ""):
        self.file = file
        self.path = path

    def __truediv__(self, key) -> "_Where":
        if isinstance(key, int):
            return _Where(self.file, f"{self.path}[{key}]")
        return _Where(self.file, f"{self.path}.{key}" if self.path else str(key))

    def error(self, message: str) -> InputError:
        return InputError(f"{self.file}: {self.path}: {message}" if self.path else f"{self.file}: {message}")


def _mapping(value, where: _Where, allowed: tuple, required: tuple = ()) -> dict:
    if not isinstance(value, dict):
        raise where.error(f"must be a mapping, got {type_name(value)}")
    for key in value:
        if not isinstance(key, str):
            raise (where / str(key)).error(f"a key must be a word, got {type_name(key)} {key!r}")
        if key not in allowed:
            close = difflib.get_close_matches(str(key), allowed, n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else f" (valid: {', '.join(allowed)})"
            raise (where / key).error(f"unknown key{hint}")
    for key in required:
        if key not in value:
            raise where.error(f"missing required key '{key}'")
    return value


def _dict(value, where: _Where) -> dict:
    """A mapping of names (tolerances, faults, include parameters), or nothing."""
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise where.error(f"must be a mapping of names, got {type_name(value)}")
    for key in value:
        if not isinstance(key, str):
            raise (where / str(key)).error(f"a name must be a word, got {type_name(key)} {key!r}")
    return value


def _parameter_value(table, name: str, value, where: str) -> float:
    """A parameter override from a file: a real number (never true/false or quoted text), in range, not a fault."""
    p = table.check_name(name, where)
    if p.group == "fault":
        raise InputError(f"{where}: fault parameters are set by the faults section (faults.<family>: probability, "
                         "severity, onset), never as a fixed parameter")
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(f"{where}: {name} must be a number, got {value!r}")
    return table.check_value(name, value, where)


def _number(value, where: _Where, low=-math.inf, high=math.inf, integer=False, strict_low=False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise where.error(f"must be a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise where.error(f"must be finite, got {value!r}")
    if integer and v != int(v):
        raise where.error(f"must be an integer, got {value!r}")
    if (strict_low and v <= low) or v < low:
        raise where.error(f"must be {'>' if strict_low else '>='} {low:g}, got {v:g}")
    if v > high:
        raise where.error(f"must be <= {high:g}, got {v:g}")
    return v


@dataclass(frozen=True)
class Distribution:
    """A one-dimensional distribution; ``relative`` values are fractions of the nominal value."""

    kind: str
    params: dict
    relative: bool

    def ppf(self, u: np.ndarray, nominal: float | np.ndarray) -> np.ndarray:
        p = self.params
        if self.kind == "normal":
            x = stats.norm.ppf(u, loc=p.get("mean", 0.0 if self.relative else nominal), scale=p["sd"])
        elif self.kind == "truncnormal":
            loc = p.get("mean", 0.0 if self.relative else nominal)
            a, b = (p["low"] - loc) / p["sd"], (p["high"] - loc) / p["sd"]
            x = stats.truncnorm.ppf(u, a, b, loc=loc, scale=p["sd"])
        elif self.kind == "uniform":
            x = p["low"] + (p["high"] - p["low"]) * u
        elif self.kind == "triangular":
            c = (p["mode"] - p["low"]) / (p["high"] - p["low"])
            x = stats.triang.ppf(u, c, loc=p["low"], scale=p["high"] - p["low"])
        elif self.kind == "lognormal":
            # median = nominal (or `median`), sigma in log space; relative: a multiplicative factor
            median = p.get("median", 1.0 if self.relative else nominal)
            x = median * np.exp(p["sigma"] * stats.norm.ppf(u))
            return nominal * x if self.relative else x
        else:  # pragma: no cover - validated
            raise ValueError(self.kind)
        return nominal * (1.0 + x) if self.relative else x

    def support(self, nominal: float) -> tuple[float, float]:
        with np.errstate(all="ignore"):  # an overflowing distribution gives inf, refused by the caller
            v = self.ppf(np.array([U_CLIP, 1 - U_CLIP]), nominal)
        return float(np.min(v)), float(np.max(v))


def _distribution(value, where: _Where, default_relative: bool = False) -> Distribution:
    spec = _mapping(value, where, ("dist", "mean", "sd", "low", "high", "mode", "median", "sigma", "relative"), ("dist",))
    kind = spec["dist"]
    if kind not in DISTRIBUTIONS:
        close = difflib.get_close_matches(str(kind), DISTRIBUTIONS, n=1)
        hint = f" (did you mean '{close[0]}'?)" if close else f" (valid: {', '.join(DISTRIBUTIONS)})"
        raise (where / "dist").error(f"unknown distribution '{kind}'{hint}")
    needed = {"normal": ("sd",), "truncnormal": ("sd", "low", "high"), "uniform": ("low", "high"),
              "lognormal": ("sigma",), "triangular": ("low", "mode", "high")}[kind]
    optional = {"normal": ("mean",), "truncnormal": ("mean",), "lognormal": ("median",)}.get(kind, ())
    params = {}
    for key in spec:
        if key in ("dist", "relative"):
            continue
        if key not in needed + optional:
            raise (where / key).error(f"not a parameter of a {kind} distribution (it takes {', '.join(needed + optional)})")
        params[key] = _number(spec[key], where / key)
    for key in needed:
        if key not in params:
            raise where.error(f"{kind} distribution needs '{key}'")
    if "sd" in params and params["sd"] <= 0:
        raise (where / "sd").error(f"must be > 0, got {params['sd']:g}")
    if "sigma" in params and params["sigma"] <= 0:
        raise (where / "sigma").error(f"must be > 0, got {params['sigma']:g}")
    if "low" in params and "high" in params and params["low"] >= params["high"]:
        raise where.error(f"low ({params['low']:g}) must be below high ({params['high']:g})")
    if kind == "triangular" and not (params["low"] <= params["mode"] <= params["high"]):
        raise (where / "mode").error(f"must lie within [low, high], got {params['mode']:g}")
    if kind == "lognormal" and "median" in params and params["median"] <= 0:
        raise (where / "median").error("must be > 0")
    relative = spec.get("relative", default_relative)
    if not isinstance(relative, bool):
        raise (where / "relative").error(f"must be true or false, got {relative!r}")
    return Distribution(kind, params, relative)


@dataclass(frozen=True)
class Onset:
    """When a fault acts: fixed onset time (or a distribution of it) and a drift time to full severity."""

    time_s: float | None
    time_dist: Distribution | None
    ramp_s: float
    description: str


def _onset(value, where: _Where, duration: float, span: str = "the test") -> Onset:
    """``span`` names the time line onsets must fall in (a programme: every test, the same onset in each)."""
    if value is None or (isinstance(value, str) and value == "at_start"):
        return Onset(0.0, None, 0.0, "at_start")
    if isinstance(value, str):
        raise where.error(f"must be at_start, {{time_s: ...}} or {{drift: {{start_s, end_s}}}}, got {value!r}")
    spec = _mapping(value, where, ("time_s", "drift"))
    if len(spec) != 1:
        raise where.error("give exactly one of 'time_s' or 'drift' (or the word at_start)")
    if "time_s" in spec:
        t = spec["time_s"]
        if isinstance(t, dict):
            dist = _distribution(t, where / "time_s")
            low, high = dist.support(0.0)
            if low < 0 or high > duration:
                raise (where / "time_s").error(f"onset times must lie within {span} [0, {duration:g}] s, got [{low:g}, {high:g}]")
            return Onset(None, dist, 0.0, f"at a time drawn from {dist.kind}")
        t = _number(t, where / "time_s", 0.0, duration)
        return Onset(t, None, 0.0, f"at t = {t:g} s")
    drift = _mapping(spec["drift"], where / "drift", ("start_s", "end_s"), ("start_s", "end_s"))
    a = _number(drift["start_s"], where / "drift" / "start_s", 0.0, duration)
    b = _number(drift["end_s"], where / "drift" / "end_s", 0.0, duration)
    if b <= a:
        raise (where / "drift").error(f"end_s ({b:g}) must be after start_s ({a:g})")
    return Onset(a, None, b - a, f"drifting from t = {a:g} s to full severity at {b:g} s")


@dataclass(frozen=True)
class Fault:
    family: str
    probability: float
    severity: Distribution
    onset: Onset
    options: tuple = ()  # names of the family's options switched on (sims.faults.FaultFamily.options), e.g. ("jam",)
    occurrence_per_hour: float | None = None  # prior rate for the FMEA report (optional here)
    occurrence_error_factor: float | None = None  # lognormal error factor of that rate (95th / 50th percentile)
    occurrence_source: str = ""  # where the rate comes from (handbook, field data, "assumed: ...")


@dataclass(frozen=True)
class Criterion:
    name: str
    metric: str
    op: str
    threshold: float
    per_stroke: bool  # threshold given as a fraction of each variant's stroke
    absolute: bool  # compare |metric| (signed metrics such as steady_state_error_m)
    effect: str
    severity: int | None
    text: str
    test: str = ""  # the programme test whose metric it judges ("" in a single-profile campaign)
    ftti_s: float | None = None  # fault-tolerant time interval after the fault's onset (for the FMEA's detection)
    reaction_s: float = 0.0  # the system's reaction time after an alarm (it must end within the FTTI)
    # "typed in" (severity: N), "consequence" (severity: consequence: S from the consequence table at report
    # time, fmea/tables/severity_turbine_consequence.csv or fmea.severity_table), "none" (no severity)
    severity_source: str = "typed in"

    @property
    def column(self) -> str:
        """The results column of the judged metric (its test's, in a programme)."""
        return metric_column(self.test, self.metric)

    def threshold_for(self, stroke_m: np.ndarray) -> np.ndarray:
        return self.threshold * stroke_m if self.per_stroke else np.full_like(stroke_m, self.threshold)


_PCT_STROKE = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*%\s*(of\s+)?stroke\s*$")


def _threshold(value, where: _Where, metric: str, low_pct: float = -100.0) -> tuple[float, bool]:
    """A threshold as a number in the metric's unit, or as 'N % stroke' (N finite, within +-100 % of stroke)."""
    if isinstance(value, str):
        m = _PCT_STROKE.match(value)
        if not m:
            raise where.error(f"must be a number in the metric's unit or 'N % stroke', got {value!r}")
        if not metric.endswith("_m"):
            raise where.error(f"'% stroke' applies to position metrics (..._m), not to {metric}")
        pct = _number(float(m.group(1)), where, low_pct, 100.0)
        return pct / 100.0, True
    return _number(value, where), False


def _threshold_range(value: float, where: _Where, unit: str, duration: float, stroke_max: float) -> None:
    """A threshold the metric can reach (a criterion that can never fail is a silently wrong study)."""
    if unit == "s" and not 0.0 <= value <= duration:
        raise where.error(f"a time threshold must lie within the test [0, {duration:g}] s, got {value:g}")
    if unit == "m" and abs(value) > stroke_max:
        raise where.error(f"a position threshold must lie within +-{stroke_max:g} m (the largest stroke), got {value:g}")
    if unit in ("1", "%") and value < 0.0:
        raise where.error(f"must be >= 0, got {value:g}")


def metric_column(test: str, metric: str, kind: str = "metric") -> str:
    """A per-test results column: ``metric_<metric>`` in a single-profile campaign (its columns
    as they always were), ``metric_<test>.<metric>`` in a test programme (``kind``: metric or solver)."""
    return f"{kind}_{test}.{metric}" if test else f"{kind}_{metric}"


@dataclass(frozen=True)
class BenchTest:
    """One test a campaign runs on every variant: a profile with its settings, duration, solver and monitors.

    A single-profile campaign is one unnamed test (``name == ""``: its result columns carry no test
    prefix); a programme (``tests:``) lists named ones.
    """

    name: str
    profile: str
    profile_settings: dict
    duration_s: float
    solver: Solver
    monitors: dict
    metric_settings: dict  # the kernel's monitor and tracking-exceedance settings for this test
    model: str = ""        # the model this test runs: the campaign's, or one it embeds (ModelSpec.embeds)

    def column(self, metric: str, kind: str = "metric") -> str:
        return metric_column(self.name, metric, kind)


@dataclass
class Campaign:
    file: str
    text: str
    name: str
    model: str
    parameters: dict
    tests: list  # BenchTest, in the order the programme lists them (one unnamed test for `profile:`)
    samples: int
    seed: int
    sampling: str
    chunk_size: int
    tolerances: dict  # name -> Distribution
    faults: dict  # family -> Fault
    criteria: list
    output: Path
    description: str = ""
    fmea: dict = field(default_factory=dict)  # item, function, mission_time_h, custom rating tables (for fmea report)
    rare: object = None  # sims.campaign.rare.RareSampling when `sampling` is a rare-event mapping

    @property
    def is_programme(self) -> bool:
        return bool(self.tests[0].name)

    # The properties below describe the whole campaign for the readers that see one time line (the
    # budget guard, `sims validate`, the FMEA worksheet). A programme's time line is its tests back
    # to back in their listed order ("programme time", docs/campaigns.md).

    @property
    def profile(self) -> str:
        if not self.is_programme:
            return self.tests[0].profile
        return " + ".join(f"{t.name}={t.profile}" for t in self.tests)

    @property
    def duration_s(self) -> float:
        """Simulated seconds per variant (a programme: the sum over its tests)."""
        return float(sum(t.duration_s for t in self.tests))

    @property
    def test_start_s(self) -> dict:
        """Programme time at which each test starts (the sum of the durations before it)."""
        starts, t0 = {}, 0.0
        for t in self.tests:
            starts[t.name] = t0
            t0 += t.duration_s
        return starts

    @property
    def solver(self) -> Solver:
        """The solver (a programme: the one that takes the most steps per simulated second, for budgets)."""
        from ..guards import solver_steps
        return max((t.solver for t in self.tests), key=lambda s: solver_steps(s, 1.0))

    @property
    def monitors(self) -> dict:
        """The declared monitors (a programme: each monitor as the first test declaring it states it)."""
        out = {}
        for t in self.tests:
            for key, value in t.monitors.items():
                out.setdefault(key, value)
        return out

    @property
    def metric_settings(self) -> dict:
        """Monitor and tracking settings (a programme: those of the test of the first tracking criterion,
        whose exceedance time the programme-time column ``metric_tracking_exceed_time_s`` carries)."""
        return self.tests_by_name[self.tracking_test].metric_settings if self.tracking_test is not None else \
            self.tests[0].metric_settings

    @property
    def tracking_test(self) -> str | None:
        """The test of the first per-stroke tracking criterion: the one whose threshold-exceedance time the
        kernel records (and, in a programme, ``metric_tracking_exceed_time_s`` carries); None if none."""
        first = next((x for x in self.criteria if x.metric == "tracking_error_max_m" and x.per_stroke), None)
        return None if first is None else first.test

    @property
    def tests_by_name(self) -> dict:
        return {t.name: t for t in self.tests}

    @property
    def spec(self):
        """The campaign's ModelSpec: resolved from the registry by name (a Campaign is pickled to Dask
        workers, a ModelSpec with its compiled kernel module is not), the one way the run reaches its model."""
        return get_model(self.model)

    @property
    def identity(self) -> str:
        """Hash of everything that determines the results (what a results folder belongs to)."""
        canon = json.dumps({"campaign": yaml.safe_load(self.text), "samples": self.samples, "chunk_size": self.chunk_size},
                           sort_keys=True, default=str)
        return hashlib.sha256(canon.encode()).hexdigest()[:16]

    @property
    def n_chunks(self) -> int:
        return math.ceil(self.samples / self.chunk_size)


TOP_KEYS = ("name", "description", "model", "parameters", "profile", "tests", "duration", "solver", "samples", "seed",
            "sampling", "chunk_size", "tolerances", "faults", "criteria", "monitors", "output", "include", "fmea")
TEST_KEYS = ("name", "model", "profile", "duration", "solver", "monitors")  # a test of a programme: its own run settings
CRITERION_KEYS = ("name", "metric", "op", "threshold", "abs", "effect", "severity", "ftti_s", "reaction_s")  # + test, in a programme
SOLVER_KEYS = ("rtol", "atol", "dt")  # dt: a fixed step instead of error control (comparisons)
FMEA_KEYS = ("item", "function", "mission_time_h", "exposure_time_h", "exposure", "false_alarm_limit", "team", "date",
             "revision", "occurrence_table", "detection_table", "action_priority_table", "severity_table",
             "safety_function")
EXPOSURES = ("design_life", "proof_test_interval")  # what fmea.exposure_time_h is (docs/fmea.md)
# fmea.safety_function: the FMEDA of the safety function (fmea/fmeda.py, docs/fmea.md "FMEDA")
SAFETY_FUNCTION_KEYS = ("name", "criteria", "safe_criteria", "diagnostics", "proof_test_interval_h", "mttr_h", "mrt_h")


def _safety_function(spec, where: _Where, criteria: list, bench_tests: list) -> dict:
    """``fmea.safety_function`` checked: dangerous and safe criteria are the campaign's and disjoint; each
    diagnostic is a declared monitor or a programme test whose criteria judge neither; the times are > 0 h."""
    sf = _mapping(spec, where, SAFETY_FUNCTION_KEYS,
                  required=("name", "criteria", "diagnostics", "proof_test_interval_h", "mttr_h", "mrt_h"))
    if not isinstance(sf["name"], str) or not sf["name"].strip():
        raise (where / "name").error("must be a non-empty text")
    known = [c.name for c in criteria]
    lists = {}
    for key in ("criteria", "safe_criteria", "diagnostics"):
        value = sf.get(key, [])
        if not isinstance(value, list) or not all(isinstance(x, str) for x in value):
            raise (where / key).error("must be a list of names")
        lists[key] = value
    if not lists["criteria"]:
        raise (where / "criteria").error("must name at least one criterion (the dangerous failure of the function)")
    for key in ("criteria", "safe_criteria"):
        for name in lists[key]:
            if name not in known:
                raise (where / key).error(f"{name}: no such criterion (criteria: {', '.join(known)})")
    both = sorted(set(lists["criteria"]) & set(lists["safe_criteria"]))
    if both:
        raise (where / "safe_criteria").error(f"{', '.join(both)}: also a dangerous criterion")
    monitors = sorted({m for t in bench_tests for m in t.monitors})
    tests = [t.name for t in bench_tests if t.name]
    judged = set(lists["criteria"]) | set(lists["safe_criteria"])
    for name in lists["diagnostics"]:
        if name not in monitors and name not in tests:
            raise (where / "diagnostics").error(f"{name}: neither a declared monitor ({', '.join(monitors) or 'none'}) "
                                                f"nor a test of the programme ({', '.join(tests) or 'none'})")
        clash = sorted(c.name for c in criteria if c.test == name and c.name in judged)
        if clash:
            raise (where / "diagnostics").error(f"{name}: its criteria {', '.join(clash)} judge the safety function "
                                                "itself; a diagnostic test must be another test")
    for key in ("proof_test_interval_h", "mttr_h", "mrt_h"):
        _number(sf[key], where / key, 0.0, 1e7, strict_low=key == "proof_test_interval_h")
    return {"name": sf["name"].strip(), **lists, **{k: float(sf[k]) for k in ("proof_test_interval_h", "mttr_h", "mrt_h")}}


def _test_run(spec: dict, where: _Where, model) -> dict:
    """The run settings of one test (``profile``, ``duration``, ``solver`` of ``spec``, a campaign or a
    programme's test): profile name and settings, the built profile, the solver."""
    prof_spec = spec["profile"]
    if isinstance(prof_spec, str):
        prof_name, prof_settings = prof_spec, {}
    else:
        prof_spec = _mapping(prof_spec, where / "profile", ("name", "settings"), ("name",))
        prof_name, prof_settings = prof_spec["name"], _dict(prof_spec.get("settings"), where / "profile" / "settings")
        if not isinstance(prof_name, str):
            raise (where / "profile" / "name").error(f"must be text, got {type_name(prof_name)}")
        for key, value in prof_settings.items():
            _number(value, where / "profile" / "settings" / key)
    profile_names = model.profiles.PROFILE_NAMES
    if prof_name not in profile_names:
        close = difflib.get_close_matches(str(prof_name), profile_names, n=1)
        hint = f" (did you mean '{close[0]}'?)" if close else f" (valid: {', '.join(profile_names)})"
        raise (where / "profile").error(f"unknown profile '{prof_name}'{hint}")
    duration = _number(spec["duration"], where / "duration", 0.0, 3600.0, strict_low=True) if "duration" in spec else None
    profile = model.profiles.build_profile(prof_name, prof_settings, duration, where=f"{where.file}: {(where / 'profile').path}")
    solver_spec = _mapping(spec.get("solver") or {}, where / "solver", SOLVER_KEYS)
    solver_where = where / "solver"
    if "dt" in solver_spec and ("rtol" in solver_spec or "atol" in solver_spec):
        raise solver_where.error("give either a fixed step (dt) or tolerances (rtol/atol), not both")
    if not model.error_control and ("rtol" in solver_spec or "atol" in solver_spec):
        raise solver_where.error(f"model {model.name} runs a fixed step only (give solver.dt or nothing)")
    if "dt" in solver_spec or not model.error_control:
        own_dt = getattr(profile, "default_dt", None)
        default_dt = own_dt(model.default_dt_s) if own_dt else model.default_dt_s
        solver = Solver(fixed_dt_s=_number(solver_spec.get("dt", default_dt), solver_where / "dt", 0.0, 0.01, strict_low=True))
    else:
        from ..simulate import default_tolerances
        d_rtol, d_atol = default_tolerances(model)
        solver = Solver(rtol=_number(solver_spec.get("rtol", d_rtol), solver_where / "rtol", 1e-12, 0.1),
                        atol=_number(solver_spec.get("atol", d_atol), solver_where / "atol", 0.0, strict_low=True))
    return {"prof_name": prof_name, "prof_settings": prof_settings, "profile": profile, "solver": solver}


def _test_model(tspec: dict, where: _Where, model):
    """The model a programme's test runs (``model:``): the campaign's, or one the campaign's model embeds
    (the actuator inside a plant), which then runs on its own parameters and faults of the same draws."""
    name = tspec.get("model", model.name)
    if not isinstance(name, str):
        raise (where / "model").error(f"must be a model name, got {type_name(name)}")
    if name == model.name:
        return model
    if name not in model.embeds:
        inside = f"it embeds {', '.join(model.embeds)}" if model.embeds else "it embeds no other model"
        raise (where / "model").error(f"a test runs the campaign's model {model.name} or one it embeds ({inside}), "
                                      f"not '{name}'")
    return get_model(name, f"{where.file}: {(where / 'model').path}")


def _criterion_test(cspec: dict, where: _Where, tests: dict) -> dict:
    """The programme test a criterion names (``test:``)."""
    name = cspec["test"]
    if not isinstance(name, str):
        raise (where / "test").error(f"must be a test name, got {type_name(name)}")
    if name not in tests:
        close = difflib.get_close_matches(name, list(tests), n=1)
        hint = f" (did you mean '{close[0]}'?)" if close else f" (tests: {', '.join(tests)})"
        raise (where / "test").error(f"no test named '{name}' in tests{hint}")
    return tests[name]


def _monitors(test: dict, model, criteria: list) -> tuple[dict, dict]:
    """A test's monitors (as written) and its kernel metric settings: the monitors' bands and delays, and
    the threshold of its first per-stroke tracking criterion (whose first exceedance the kernel records)."""
    where, profile = test["where"] / "monitors", test["profile"]
    monitors = _mapping(test["monitors"] or {}, where, ("position_deviation", "pressure_band"))
    settings = {}
    if "position_deviation" in monitors:
        m = _mapping(monitors["position_deviation"], where / "position_deviation", ("band", "delay_s"), ("band",))
        band, per = _threshold(m["band"], where / "position_deviation" / "band", "x_m")
        if not per:
            raise (where / "position_deviation" / "band").error("give the band as 'N % stroke'")
        if band <= 0:
            raise (where / "position_deviation" / "band").error(f"must be > 0 % stroke, got {band * 100:g} %")
        settings["position_alarm_band"] = band
        settings["position_alarm_delay_s"] = _number(m.get("delay_s", 0.2), where / "position_deviation" / "delay_s",
                                                     0.0, profile.duration_s)
    if "pressure_band" in monitors:
        m = _mapping(monitors["pressure_band"], where / "pressure_band", ("band_pa", "delay_s"), ("band_pa",))
        settings["pressure_alarm_band_pa"] = _number(m["band_pa"], where / "pressure_band" / "band_pa", 0.0, 1e9,
                                                     strict_low=True)
        settings["pressure_alarm_delay_s"] = _number(m.get("delay_s", 0.2), where / "pressure_band" / "delay_s",
                                                     0.0, profile.duration_s)
    tracking = [c for c in criteria if c.metric == "tracking_error_max_m" and c.per_stroke]
    if tracking:
        settings["exceed_threshold"] = tracking[0].threshold
    try:
        model.metric_settings(profile, settings, f"{where.file}: {where.path}")
    except InputError:
        raise where.error(f"model {model.name} has no such monitors") from None
    return monitors, settings


def load_campaign(path: str | Path, samples: int | None = None, output: str | Path | None = None) -> Campaign:
    path = Path(path)
    return parse_campaign(read_text(path, "campaign file"), path, samples, output)


def parse_campaign(text: str, path: str | Path, samples: int | None = None, output: str | Path | None = None) -> Campaign:
    """Validate campaign text; ``path`` names it in errors and anchors relative includes."""
    path = Path(path)
    where = _Where(str(path))
    raw = load_yaml(text, where.file)
    if raw is None:
        raise where.error("empty file")
    # A rare-event `sampling` mapping (sims/campaign/rare.py) has its own budget, sampling.max_variants.
    rare_spec = raw["sampling"] if isinstance(raw, dict) and isinstance(raw.get("sampling"), dict) else None
    spec = _mapping(raw, where, TOP_KEYS, ("name", "model"))
    if "profile" not in spec and "tests" not in spec:
        raise where.error("missing required key 'profile' (or 'tests', a test programme)")
    if rare_spec is None and "samples" not in spec:
        raise where.error("missing required key 'samples'")
    name = spec["name"]
    if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,99}", name):
        raise (where / "name").error("must be a word of letters, digits, '_', '-' or '.', starting with a letter or digit")
    for key in ("model", "description", "output", "include"):
        if key in spec and not isinstance(spec[key], str):
            raise (where / key).error(f"must be text, got {type_name(spec[key])}")
    model = get_model(spec["model"], f"{where.file}: model")
    table = model.table

    # `include`: parameter overrides from another file (e.g. the YAML written by `sims diagnose --out`).
    parameters = {}
    if "include" in spec:
        inc_path = (path.parent / spec["include"]).resolve()
        if not inc_path.exists():
            raise (where / "include").error(f"{inc_path}: file not found")
        inc = load_yaml(read_text(inc_path, "include file"), str(inc_path)) or {}
        inc_params = inc.get("parameters", inc) if isinstance(inc, dict) else None
        if not isinstance(inc_params, dict):
            raise (where / "include").error(f"{inc_path} holds no parameter mapping")
        inc_where = _Where(str(inc_path), "parameters" if "parameters" in inc else "")
        for k, v in _dict(inc_params, inc_where).items():
            parameters[k] = _parameter_value(table, k, v, f"{inc_path}: {(inc_where / k).path}")
    for k, v in _dict(spec.get("parameters"), where / "parameters").items():
        parameters[k] = _parameter_value(table, k, v, f"{where.file}: parameters.{k}")

    if "tests" in spec and "profile" in spec:
        raise (where / "tests").error("give either profile (one test) or tests (a test programme), not both")
    if "tests" in spec:
        for key in ("duration", "solver", "monitors"):
            if key in spec:
                raise (where / key).error(f"a test programme sets {key} per test (tests[i].{key}), not for the campaign")
        tests_spec = spec["tests"]
        if not isinstance(tests_spec, list):
            raise (where / "tests").error(f"must be a list of tests (- {{name: ..., profile: ...}}), got {type_name(tests_spec)}")
        if not tests_spec:
            raise (where / "tests").error("must list at least one test")
        tests = []
        for i, tspec in enumerate(tests_spec):
            w = where / "tests" / i
            tspec = _mapping(tspec, w, TEST_KEYS, ("name", "profile"))
            tname = tspec["name"]
            if not isinstance(tname, str) or not re.fullmatch(r"[a-z][a-z0-9_]{0,39}", tname):
                raise (w / "name").error("must be a lower-case word (letters, digits, '_'; starting with a letter)")
            if tname in (t["name"] for t in tests):
                raise (w / "name").error(f"duplicate test name '{tname}'")
            test_model = _test_model(tspec, w, model)
            tests.append(dict(_test_run(tspec, w, test_model), name=tname, where=w, monitors=tspec.get("monitors"),
                              model=test_model))
    else:
        tests = [dict(_test_run(spec, where, model), name="", where=where, monitors=spec.get("monitors"), model=model)]
    programme = bool(tests[0]["name"])
    by_name = {t["name"]: t for t in tests}
    shortest = min(tests, key=lambda t: t["profile"].duration_s)
    onset_span = f"every test (the shortest, {shortest['name']})" if programme else "the test"

    if rare_spec is not None and "samples" in spec:
        raise (where / "samples").error("a rare-event campaign's budget is sampling.max_variants; remove samples")
    n = samples if samples is not None else spec.get("samples", 1)
    n_where = _Where("--samples") if samples is not None else where / "samples"
    if isinstance(n, bool) or not isinstance(n, int) or n <= 0:
        raise n_where.error(f"must be a positive integer, got {n!r}")
    seed = spec.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**63:
        raise (where / "seed").error(f"must be an integer in [0, 2^63), got {seed!r}")
    sampling = spec.get("sampling", "random")
    if rare_spec is None and sampling not in SAMPLINGS:
        raise (where / "sampling").error(f"must be one of {', '.join(SAMPLINGS)}, got {sampling!r}")
    chunk = spec.get("chunk_size", 4096)
    if isinstance(chunk, bool) or not isinstance(chunk, int) or chunk <= 0:
        raise (where / "chunk_size").error(f"must be a positive integer, got {chunk!r}")

    nominal = {p.name: parameters.get(p.name, p.default) for p in table.parameters}
    tolerances = {}
    for pname, dspec in _dict(spec.get("tolerances"), where / "tolerances").items():
        w = where / "tolerances" / pname
        p = table.by_name.get(pname)
        if p is None:
            raise w.error(f"unknown parameter of model {model.name}{table.suggest(pname)}")
        if p.group == "fault":
            raise w.error("fault parameters are set by the faults section, not by tolerances")
        dist = _distribution(dspec, w)
        low, high = dist.support(nominal[pname])
        if not (math.isfinite(low) and math.isfinite(high)):
            raise w.error(f"the distribution gives non-finite values of {pname} ([{low:g}, {high:g}]); check its parameters")
        if low < p.min or high > p.max:
            raise w.error(f"drives {pname} to [{low:.4g}, {high:.4g}] {p.unit}, outside its allowed range "
                          f"[{p.min:g}, {p.max:g}]; narrow it or use truncnormal")
        tolerances[pname] = dist

    faults = {}
    for family, fspec in _dict(spec.get("faults"), where / "faults").items():
        w = where / "faults" / family
        if family not in model.fault_families:
            close = difflib.get_close_matches(str(family), model.fault_families, n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else f" (valid: {', '.join(model.fault_families)})"
            raise w.error(f"unknown fault family{hint}")
        option_names = tuple(sorted({o.name for f in FAMILIES.values() for o in f.options}))
        fspec = _mapping(fspec, w, ("probability", "severity", "onset", *option_names, "occurrence_per_hour",
                                       "occurrence_error_factor", "occurrence_source"), ("probability", "severity"))
        prob = _number(fspec["probability"], w / "probability")
        if not 0.0 <= prob <= 1.0:
            raise (w / "probability").error(f"must be between 0 and 1, got {prob:g}")
        sev_spec = fspec["severity"]
        if isinstance(sev_spec, dict):
            sev = _distribution(sev_spec, w / "severity")
        else:  # a fixed severity: the degenerate uniform distribution
            fixed = _number(sev_spec, w / "severity")
            sev = Distribution("uniform", {"low": fixed, "high": fixed}, False)
        low, high = sev.support(0.0)
        if not (low >= 0.0 and high <= 1.0):  # also catches NaN
            raise (w / "severity").error(f"severity must lie within [0, 1], the distribution gives [{low:.4g}, {high:.4g}]")
        onset = _onset(fspec.get("onset", "at_start"), w / "onset", shortest["profile"].duration_s, onset_span)
        options = []
        for option in option_names:  # (not `name`: the campaign's name is read into that variable)
            value = fspec.get(option, False)
            if not isinstance(value, bool):
                raise (w / option).error("must be true or false")
            if value and FAMILIES[family].option(option) is None:
                having = ", ".join(f.name for f in FAMILIES.values() if f.option(option)) or "none"
                raise (w / option).error(f"{family} has no option '{option}' (families with it: {having})")
            if value:
                options.append(option)
        occ = fspec.get("occurrence_per_hour")
        if occ is not None:
            occ = _number(occ, w / "occurrence_per_hour", 0.0, 1.0)
        error_factor = fspec.get("occurrence_error_factor")
        if error_factor is not None:
            error_factor = _number(error_factor, w / "occurrence_error_factor", 1.0, 1e3)
        source = fspec.get("occurrence_source", "")
        if not isinstance(source, str):
            raise (w / "occurrence_source").error("must be text")
        faults[family] = Fault(family, prob, sev, onset, tuple(options), occ, error_factor, source.strip())

    criteria = []
    seen = set()
    criteria_spec = spec.get("criteria") or []
    if not isinstance(criteria_spec, list):
        raise (where / "criteria").error(f"must be a list of criteria (- {{name: ..., metric: ...}}), got {type_name(criteria_spec)}")
    stroke_max = table.by_name[model.stroke_parameter].max if model.stroke_parameter in table.by_name else math.inf
    for i, cspec in enumerate(criteria_spec):
        w = where / "criteria" / i
        cspec = _mapping(cspec, w, CRITERION_KEYS + (("test",) if programme else ()),
                         ("name", "metric", "threshold", "effect") + (("test",) if programme else ()))
        test = _criterion_test(cspec, w, by_name) if programme else tests[0]
        profile, prof_name, test_model = test["profile"], test["prof_name"], test["model"]
        units = {m[0]: m[1] for m in test_model.metrics}
        cname = cspec["name"]
        if not isinstance(cname, str) or not re.fullmatch(r"[a-z0-9_]+", cname):
            raise (w / "name").error("must be lower-case letters, digits and '_'")
        if cname in seen:
            raise (w / "name").error(f"duplicate criterion name '{cname}'")
        seen.add(cname)
        metric = cspec["metric"]
        metric_names = test_model.metric_names
        if not isinstance(metric, str):
            raise (w / "metric").error(f"must be a metric name, got {type_name(metric)}")
        if metric not in metric_names:
            close = difflib.get_close_matches(str(metric), metric_names, n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else f" (valid: {', '.join(metric_names)})"
            raise (w / "metric").error(f"unknown metric '{metric}' of model {test_model.name}{hint}")
        why_not = test_model.metric_applicable(metric, profile)
        if why_not:
            of_test = f" of test {test['name']} (model {test_model.name})" if programme else ""
            raise (w / "metric").error(f"{metric} is not defined for profile {prof_name}{of_test} ({why_not})")
        op = cspec.get("op", ">")
        if not isinstance(op, str) or op not in OPERATORS:
            raise (w / "op").error(f"must be one of {', '.join(OPERATORS)}, got {op!r}")
        thr, per_stroke = _threshold(cspec["threshold"], w / "threshold", metric)
        if not per_stroke:
            _threshold_range(thr, w / "threshold", units.get(metric, ""), profile.duration_s, stroke_max)
        sev = cspec.get("severity")
        severity_source = "none" if sev is None else "typed in"
        if sev == "consequence":  # S from what happens to the plant (the FMEA's consequence table)
            sev, severity_source = None, "consequence"
        elif sev is not None:
            if isinstance(sev, str):
                raise (w / "severity").error(f"must be an integer 1-10 or 'consequence', got {sev!r}")
            sev = int(_number(sev, w / "severity", 1, 10, integer=True))
        if not isinstance(cspec["effect"], str) or not cspec["effect"].strip():
            raise (w / "effect").error("must be a non-empty text")
        absolute = cspec.get("abs", False)
        if not isinstance(absolute, bool):
            raise (w / "abs").error("must be true or false")
        rule = f"{'|' + metric + '|' if absolute else metric} {op} {cspec['threshold']}"
        ftti = cspec.get("ftti_s")
        if ftti is not None:
            ftti = _number(ftti, w / "ftti_s", 0.0, 1e6, strict_low=True)
        reaction = _number(cspec.get("reaction_s", 0.0), w / "reaction_s", 0.0, 1e6)
        criteria.append(Criterion(cname, metric, op, thr, per_stroke, absolute, cspec["effect"].strip(), sev, rule,
                                  test["name"], ftti, reaction, severity_source))

    bench_tests = [BenchTest(t["name"], t["prof_name"], t["prof_settings"], t["profile"].duration_s, t["solver"],
                             *_monitors(t, t["model"], [c for c in criteria if c.test == t["name"]]), model=t["model"].name)
                   for t in tests]

    fmea = _mapping(spec.get("fmea") or {}, where / "fmea", FMEA_KEYS)
    for key in ("mission_time_h", "exposure_time_h"):
        if key in fmea:
            _number(fmea[key], where / "fmea" / key, 0.0, 1e7, strict_low=True)
    if "mission_time_h" in fmea and "exposure_time_h" in fmea:
        raise (where / "fmea" / "exposure_time_h").error("give exposure_time_h or the older mission_time_h, not both")
    if "exposure" in fmea and fmea["exposure"] not in EXPOSURES:
        raise (where / "fmea" / "exposure").error(f"must be one of {', '.join(EXPOSURES)}, got {fmea['exposure']!r}")
    if "exposure" in fmea and "exposure_time_h" not in fmea:
        raise (where / "fmea" / "exposure").error("names what exposure_time_h is: give exposure_time_h too")
    if "false_alarm_limit" in fmea:
        _number(fmea["false_alarm_limit"], where / "fmea" / "false_alarm_limit", 0.0, 1.0)
    for key in ("team", "date", "revision"):  # header of the FMEA form; YAML reads 2026-12-16 as a date, 3 as a number
        if key in fmea:
            if isinstance(fmea[key], bool) or not isinstance(fmea[key], (str, int, float, datetime.date)):
                raise (where / "fmea" / key).error("must be text")
            fmea[key] = str(fmea[key])
    for key in ("item", "function", "occurrence_table", "detection_table", "action_priority_table", "severity_table"):
        if key in fmea and not isinstance(fmea[key], str):
            raise (where / "fmea" / key).error("must be a file path" if key.endswith("_table") else "must be text")
    if "safety_function" in fmea:
        fmea["safety_function"] = _safety_function(fmea["safety_function"], where / "fmea" / "safety_function", criteria,
                                                   bench_tests)

    out = Path(output) if output is not None else Path(spec.get("output", f"results/{name}"))
    if rare_spec is not None:
        if programme:
            raise (where / "sampling").error("rare-event sampling runs a single-profile campaign (profile:), "
                                             "not a test programme (tests:)")
        from .rare import parse_rare_sampling
        rare = parse_rare_sampling(rare_spec, where / "sampling", criteria, model, tolerances, faults,
                                   budget_override=samples)
        sampling, n = rare.method, rare.max_variants
    else:
        rare = None
    return Campaign(file=str(path), text=text, name=name, model=model.name, parameters=parameters, tests=bench_tests,
                    samples=int(n), seed=seed, sampling=sampling, chunk_size=chunk, tolerances=tolerances, faults=faults,
                    criteria=criteria, output=out, description=str(spec.get("description", "")), fmea=dict(fmea),
                    rare=rare)
