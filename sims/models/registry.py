"""What a model provides to the core, the CLI and the campaigns.

The defaults are the position-tracking machinery (sims.core.tracking, the
command profiles of sims.profiles, the tracking metrics of sims.core.metrics);
a model with other inputs or metrics (camless) passes its own.
"""
from __future__ import annotations

import importlib
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Callable

from .. import profiles as command_profiles
from ..core import metrics as tracking_metrics
from ..core import tracking
from ..parameters import ParameterTable, model_table


@dataclass(frozen=True)
class SimulateOption:
    """A ``sims simulate`` option that only some models have (e.g. servo's ``--from-hopsan``).

    The CLI adds every model's options to its parser and refuses one the chosen model does not declare;
    ``run(spec, args)`` does the whole command when the option is given and returns the exit status.
    """
    flag: str          # "--from-hopsan"
    metavar: str
    help: str
    run: Callable      # (spec, args) -> int


@dataclass(frozen=True)
class ModelSpec:
    name: str
    description: str
    table: ParameterTable
    state_names: tuple
    output_names: tuple
    fault_families: tuple                  # names of the sims.faults families the model has
    default_dt_s: float                    # the fixed step of --dt comparisons (and of models without error control)
    kernel: ModuleType                     # the model's compiled kernel module
    metrics: tuple = tracking_metrics.METRICS  # (name, unit, description) per online metric
    profiles: ModuleType = command_profiles  # module with PROFILE_NAMES and build_profile(name, settings, duration_s, where)
    error_control: bool = True             # False: the model's kernel runs a fixed step only (camless)
    default_tolerance: float | None = None  # rtol = atol when a run gives none (None: sims.core.solver's defaults)
    stroke_parameter: str = "stroke_m"     # what "N % stroke" thresholds refer to
    metric_settings: Callable = tracking.metric_settings      # (profile, overrides, where) -> settings vector
    metric_applicable: Callable = tracking.metric_applicable  # (metric, profile) -> None or why not
    run_kernel: Callable = tracking.run_kernel                # (spec, params, profile, dt, settings, record, every, block)
    solve_reference: Callable = tracking.solve_reference      # (spec, params_column, profile, t_eval, ...)
    variant_steps_per_s: float = 1.2e7     # run-time estimate: variant-steps per second on one core (measured, st_lp/servo/eha 1.2-1.3e7)
    simulate_options: tuple = ()           # SimulateOption per model-specific ``sims simulate`` flag
    fault_effects: dict = None             # family -> what it does in this model (the FMEA's failure mode text)
    diagnosis: object = None               # sims.diagnose setup (baseline knobs, candidate effects), None: not diagnosable
    embeds: tuple = ()                     # models whose parameters and faults this one contains by name (a plant
                                           # around an actuator): a programme's test may run one of them alone

    @property
    def metric_names(self) -> tuple:
        return tuple(m[0] for m in self.metrics)


def declare_model(package: str, description: str, default_dt_s: float, table: ParameterTable | None = None,
                  **options) -> ModelSpec:
    """The ModelSpec of the model package ``package`` (its ``__name__``), from the package's files by
    convention: ``parameters.csv`` (the table and the fault families, sims.parameters.model_table), ``rhs.py`` (STATE_NAMES, OUTPUT_NAMES) and the
    kernel: generated from the shared block loop when the package has a ``hooks.py``
    (sims.core.block_loop.load_kernel), else its own ``kernel.py``. ``table``: a table the model composed
    itself (a plant wrapping another model's table) instead of its parameters.csv alone. ``options``: the
    other ModelSpec fields.
    """
    table = table if table is not None else model_table(package)
    rhs = importlib.import_module(f"{package}.rhs")
    if (Path(importlib.import_module(package).__file__).parent / "hooks.py").exists():
        from ..core.block_loop import load_kernel
        kernel = load_kernel(package)
    else:
        kernel = importlib.import_module(f"{package}.kernel")
    return ModelSpec(name=package.rsplit(".", 1)[1], description=description, table=table,
                     state_names=rhs.STATE_NAMES, output_names=rhs.OUTPUT_NAMES,
                     fault_families=tuple(table.fault_families), fault_effects=dict(table.fault_families),
                     default_dt_s=default_dt_s, kernel=kernel,
                     **options)
