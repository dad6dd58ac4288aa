"""Benchmark: one diagnosis with discovery of a 20 s test at 2 kHz (the short test pattern repeated), at the model's own step.

    python benchmarks/diagnose.py [--model M] [--seconds 20] [--effect steam_force] [--seed 4242] [--dt DT] [--no-discover]

The test is generated in another process (``python -m sims.diagnose.synth``) for a model whose setup
declares a command-test rig (default: the model ``sims diagnose`` takes for unlabelled data).
"""
from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # runnable as `python benchmarks/diagnose.py` from a checkout


def bench(log=print, seconds: float = 20.0, effect: str = "steam_force", seed: int = 4242, dt_s: float | None = None,
          model: str | None = None, discover: bool = True) -> dict:
    """Generate (another process) and diagnose a ``seconds``-long test; returns timing and the verdict."""
    from sims.diagnose.core import diagnose
    with tempfile.TemporaryDirectory() as tmp:
        args = [sys.executable, "-m", "sims.diagnose.synth", "--seed", str(seed), "--effect", effect,
                "--out", tmp, "--duration", str(seconds)] + (["--model", model] if model else [])
        if dt_s:
            args += ["--dt", str(dt_s)]
        subprocess.run(args, check=True, capture_output=True, cwd=ROOT)
        path = str(Path(tmp) / "test.csv")
        diagnose([path], model=model, dt_s=dt_s, keep_traces=False, discover=False)  # warm: Numba's cache load, first calls
        t0 = time.perf_counter()
        r = diagnose([path], model=model, dt_s=dt_s, keep_traces=False, discover=discover)
        wall = time.perf_counter() - t0
    out = {"test_seconds": seconds, "samples": int(seconds * 2000) + 1, "solver": r["timing"]["solver"],
           "diagnosis_seconds": wall, "variant_simulations": r["timing"]["variant_simulations"],
           "cause": r["cause"], "hidden": effect, "gain_pct": r["gain_pct"], "target_seconds": 60.0, "discover": discover,
           "discovered": [t["expression"] for t in (r.get("discovery") or {}).get("terms", [])]}
    log(f"diagnose bench: {seconds:g} s test at 2 kHz, {out['solver']}: {wall:.1f} s "
        f"({out['variant_simulations']} variant simulations), verdict {r['cause']} (hidden {effect}), gain {r['gain_pct']:.1f} %"
        + (f", discovery {'with' if discover else 'without'}: {'; '.join(out['discovered']) or 'no term kept'}"))
    return out


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", default=None)
    ap.add_argument("--seconds", type=float, default=20.0)
    ap.add_argument("--effect", default="steam_force")
    ap.add_argument("--seed", type=int, default=4242)
    ap.add_argument("--dt", type=float, default=None)
    ap.add_argument("--discover", action=argparse.BooleanOptionalAction, default=True,
                    help="time the diagnosis with discovery (default; the issue's target) or without")
    a = ap.parse_args()
    bench(seconds=a.seconds, effect=a.effect, seed=a.seed, dt_s=a.dt, model=a.model, discover=a.discover)
