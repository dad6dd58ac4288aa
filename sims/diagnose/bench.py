"""Benchmark: one diagnosis of a 20 s test at 2 kHz (the short test pattern repeated), at the model's own step."""
from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path


def bench(log=print, seconds: float = 20.0, effect: str = "steam_force", seed: int = 4242, dt_s: float | None = None) -> dict:
    """Generate (another process) and diagnose a ``seconds``-long test; returns timing and the verdict."""
    from .core import diagnose
    with tempfile.TemporaryDirectory() as tmp:
        args = [sys.executable, "-m", "sims.diagnose.synth", "--seed", str(seed), "--effect", effect,
                "--out", tmp, "--duration", str(seconds)]
        if dt_s:
            args += ["--dt", str(dt_s)]
        subprocess.run(args, check=True, capture_output=True)
        path = str(Path(tmp) / "test.csv")
        diagnose([path], dt_s=dt_s, keep_traces=False)  # warm: Numba's cache load and first-call costs
        t0 = time.perf_counter()
        r = diagnose([path], dt_s=dt_s, keep_traces=False)
        wall = time.perf_counter() - t0
    out = {"test_seconds": seconds, "samples": int(seconds * 2000) + 1, "solver": r["timing"]["solver"],
           "diagnosis_seconds": wall, "variant_simulations": r["timing"]["variant_simulations"],
           "cause": r["cause"], "hidden": effect, "gain_pct": r["gain_pct"], "target_seconds": 60.0}
    log(f"diagnose bench: {seconds:g} s test at 2 kHz, {out['solver']}: {wall:.1f} s "
        f"({out['variant_simulations']} variant simulations), verdict {r['cause']} (hidden {effect}), gain {r['gain_pct']:.1f} %")
    return out


if __name__ == "__main__":
    bench()
