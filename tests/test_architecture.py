"""The architecture's rules, read from the source: generic code never names a model; models are found.

Independent expectation: the rule itself (docs/architecture.md), checked token by token, so a comment
may cite a measurement on a model but no code path may branch on, import or list one.
"""
import ast
import io
import tokenize
from pathlib import Path

import pytest

from sims.models import model_names

ROOT = Path(__file__).resolve().parents[1]
MODELS = sorted(p.name for p in (ROOT / "sims" / "models").iterdir() if (p / "__init__.py").exists())
GENERIC = sorted(p for p in [*ROOT.joinpath("sims").rglob("*.py"), *ROOT.joinpath("fmea").rglob("*.py")]
                 if "models" not in p.relative_to(ROOT).parts and "validation" not in p.relative_to(ROOT).parts)


def code_tokens(path: Path):
    """(line, text) of every name and string token that is code (docstrings and comments left out)."""
    source = path.read_text()
    docstrings = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, (ast.Module, ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)) and node.body:
            first = node.body[0]
            if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant) and isinstance(first.value.value, str):
                docstrings.add(first.lineno)
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        if tok.type == tokenize.NAME or (tok.type == tokenize.STRING and tok.start[0] not in docstrings):
            yield tok.start[0], tok.string


def test_every_model_package_is_discovered():
    assert sorted(model_names()) == MODELS and len(MODELS) >= 4


@pytest.mark.parametrize("path", GENERIC, ids=[str(p.relative_to(ROOT)) for p in GENERIC])
def test_generic_module_names_no_model(path):
    hits = [(line, text) for line, text in code_tokens(path)
            if any(m == text.strip("'\"") or f"models.{m}" in text or f"'{m}'" in text or f'"{m}"' in text for m in MODELS)]
    assert not hits, f"{path.relative_to(ROOT)} names a model at lines {hits}"


@pytest.mark.parametrize("path", GENERIC, ids=[str(p.relative_to(ROOT)) for p in GENERIC])
def test_generic_module_imports_no_model_package(path):
    """Generic code reaches a model only through sims.models.get_model (the registry and its ModelSpec)."""
    bad = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and any(f"models.{m}" in node.module or node.module == m for m in MODELS):
            bad.append(node.lineno)
        if isinstance(node, ast.Import) and any(f"models.{m}" in a.name for a in node.names for m in MODELS):
            bad.append(node.lineno)
    assert not bad, f"{path.relative_to(ROOT)} imports a model package at lines {bad}"


UNIT_SUFFIXES = ("_pa", "_m", "_s", "_n", "_kg", "_m2", "_m3", "_m_s", "_m_s2", "_n_m", "_n_s_m", "_kg_m3", "_kg_m2",
                 "_m3_s_pa", "_m3_s_pa05", "_m3_s", "_pa_s_m3", "_1_s", "_1_m", "_rad_s", "_rpm", "_deg", "_ma", "_m3_rev", "_n_s2_m2",
                 "_w", "_nm", "_cmd", "_cmd_m", "_m_m", "_gain")
DIMENSIONLESS_ENDINGS = ("_factor", "_fraction", "_share", "_ratio", "_coefficient", "_count", "_switch",
                         "_severity", "_jam")


@pytest.mark.parametrize("model", MODELS)
def test_parameter_names_follow_the_one_naming_rule(model):
    """sims.parameters.Row: a row with a unit ends in it, a dimensionless row in what it is."""
    from sims.models import get_model
    bad = []
    for p in get_model(model).table.parameters:
        if p.unit in ("1", "-"):
            if not p.name.endswith(DIMENSIONLESS_ENDINGS):
                bad.append(p.name)
        elif not p.name.endswith(UNIT_SUFFIXES):
            bad.append(f"{p.name} [{p.unit}]")
    assert not bad, f"{model}: {bad}"
