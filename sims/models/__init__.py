"""Model registry: models are selected by name everywhere (CLI, campaigns, API).

Each model is a sub-package ``sims.models.<name>`` exposing ``MODEL`` (a
ModelSpec, usually made by ``registry.declare_model``); the registry finds them:
every sub-package of this folder is imported, none is listed by hand.
"""
from __future__ import annotations

import difflib
import importlib
import pkgutil

from ..parameters import InputError
from .registry import ModelSpec

_MODELS: dict[str, ModelSpec] | None = None


def _load() -> dict[str, ModelSpec]:
    found = {}
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        if not info.ispkg:
            continue
        module = importlib.import_module(f"{__name__}.{info.name}")
        if hasattr(module, "MODEL"):  # a package without MODEL is not (yet) a registered model
            found[module.MODEL.name] = module.MODEL
    return found


def get_model(name: str, where: str = "model") -> ModelSpec:
    global _MODELS
    if _MODELS is None:
        _MODELS = _load()
    if name not in _MODELS:
        close = difflib.get_close_matches(str(name), list(_MODELS), n=1)
        hint = f" (did you mean '{close[0]}'?)" if close else f" (available: {', '.join(_MODELS)})"
        raise InputError(f"{where}: unknown model '{name}'{hint}")
    return _MODELS[name]


def model_names() -> list[str]:
    global _MODELS
    if _MODELS is None:
        _MODELS = _load()
    return list(_MODELS)


def embedded_parameter_rows(outer: ModelSpec, inner: ModelSpec):
    """Rows of ``outer``'s parameter matrix that make ``inner``'s, in ``inner``'s order: how a test programme
    runs a model that ``outer`` embeds (``ModelSpec.embeds``, e.g. the st_lp actuator inside st_turbine) on
    the same draws. Every parameter of ``inner`` is in ``outer`` by the same name (checked here)."""
    import numpy as np
    index = {name: k for k, name in enumerate(outer.table.names)}
    missing = [name for name in inner.table.names if name not in index]
    if missing:
        raise InputError(f"model {outer.name} declares it embeds {inner.name} but lacks its parameters {', '.join(missing[:3])}")
    return np.array([index[name] for name in inner.table.names], dtype=np.int64)
