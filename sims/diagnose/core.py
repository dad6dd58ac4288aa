"""`sims diagnose`, one pipeline for every model: calibrate, show what the model gets wrong, name the cause, extend it.

The steps every model goes through here, in this order:

1. which model: ``--model``, else the ``model:`` key of the first file's sidecar (``<file>.meta.yaml``),
   else the model whose setup declares itself the one for unlabelled data (``default_for_unlabelled``);
2. its ``DiagnosisSetup`` (``ModelSpec.diagnosis``, declared in ``sims/models/<m>/diagnosis.py``);
3. the measured files, each through the setup's reader (the model's input adapter);
4. the split into fitted and held-out parts (``setup.split_parts``: --holdout files, one file split in time, or
   the last of several files held out);
5. calibration, residual analysis, screening of the candidate effects, the verdict, the extended model and
   its gain: the setup's strategy (``bic_scan`` or ``forward_selection``), which returns the report dict
   that ``report.py`` writes as text, JSON, HTML and override YAML.
"""
from __future__ import annotations

import importlib

from ..models import get_model, model_names
from ..parameters import InputError
from ..strict import load_yaml, read_text
from .setup import STRATEGIES, split_parts


def diagnosable_models() -> list[str]:
    """The registered models that declare a diagnosis setup: the one for unlabelled data first, then by name."""
    names = [name for name in model_names() if get_model(name).diagnosis is not None]
    return sorted(names, key=lambda name: (not get_model(name).diagnosis.default_for_unlabelled, name))


def _sidecar_model(path: str) -> str | None:
    """The ``model:`` key of a file's sidecar, or None (no sidecar, no key, or a sidecar the reader will refuse)."""
    from pathlib import Path
    meta_path = Path(str(path) + ".meta.yaml")
    if not meta_path.exists():
        return None
    try:
        meta = load_yaml(read_text(meta_path, "sidecar"), str(meta_path))
    except InputError:
        return None  # the file's reader reports a bad sidecar, with its own message
    model = meta.get("model") if isinstance(meta, dict) else None
    return model if isinstance(model, str) else None


def default_model(paths: list[str]) -> tuple[str, str]:
    """The model to diagnose ``paths`` with when ``--model`` is not given (see the module docstring, step 1),
    and where that choice comes from (for an error message)."""
    models = diagnosable_models()
    named = _sidecar_model(paths[0]) if paths else None
    if named is not None:
        return named, f"{paths[0]}.meta.yaml: model"
    fallback = [m for m in models if get_model(m).diagnosis.default_for_unlabelled]
    if len(fallback) != 1:
        raise InputError(f"--model: not given and {paths[0] if paths else 'the data'} names none in its sidecar "
                         f"(model: ...); diagnosable models: {', '.join(models)}")
    return fallback[0], "--model"


def resolve(model: str | None, paths: list[str]):
    """(ModelSpec, DiagnosisSetup, strategy module) of the model to diagnose ``paths`` with."""
    name, where = (model, "--model") if model is not None else default_model(paths)
    spec = get_model(name, where)
    setup = spec.diagnosis
    if setup is None:
        raise InputError(f"{where}: diagnosis is declared for {', '.join(diagnosable_models())}, not {name}")
    if setup.strategy not in STRATEGIES:
        raise InputError(f"{name}: diagnosis strategy '{setup.strategy}' is not one of {', '.join(STRATEGIES)}")
    return spec, setup, importlib.import_module(f"{__package__}.{setup.strategy}")


def diagnose(paths: list[str], model: str | None = None, holdout: list[str] = (), dt_s: float | None = None,
             keep_traces: bool = True, log=None, **options) -> dict:
    """Diagnose measured files; returns the report as a plain dict (JSON-able apart from ``_traces``).

    ``paths`` are fitted (the last is held out when there are several and no ``holdout``); ``holdout``
    files are only predicted. ``options`` go to the strategy (``full_fits``, ``max_effects``).
    """
    spec, setup, strategy = resolve(model, list(paths))
    paths, holdout = [str(p) for p in paths], [str(p) for p in holdout or ()]
    if not paths:
        raise InputError("--data: at least one measured file is needed")
    if holdout and not setup.takes_holdout:
        takes = [m for m in diagnosable_models() if get_model(m).diagnosis.takes_holdout]
        raise InputError(f"--holdout: the {spec.name} diagnosis takes no held-out files (models that do: "
                         f"{', '.join(takes) or 'none'}); for {spec.name} repeat --data (the last file is held out)")
    files = []
    for path in paths + holdout:
        data = setup.read(path, spec)
        if any(f.key == data.key for f in files):
            raise InputError(f"--data: {path} given twice (or two files with the same name)")
        files.append(data)
    fit_parts, held_parts, mode = split_parts([f.key for f in files], len(holdout),
                                              lambda: setup.split_single(files[0], paths[0]), setup.warmup_s,
                                              setup.split_single_says)
    return strategy.run(spec, setup, files, fit_parts, held_parts, mode, dt_s=dt_s, keep_traces=keep_traces,
                        log=log, **options)
