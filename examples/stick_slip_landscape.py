"""The cost landscape behind `sims diagnose`'s stick-slip pass (docs/diagnosis.md, "The stick-slip pass").

On a synthetic test with a hidden break-away friction, with every other parameter at the generator's
truth, against the break-away: the LVDT's trajectory cost J (mean squared residual over every sample, in
noise sds: 1 for a perfect model) and the slow error the pass reads (the rms of the model error in block
means over bic_scan.SLOW_WINDOW_S, in noise sds: 0 for a perfect model):

    python -m sims.diagnose.synth --seed 501 --effect stiction --out /tmp/stiction501
    python examples/stick_slip_landscape.py /tmp/stiction501            # rod stiction: a needle and a bowl
    python -m sims.diagnose.synth --seed 513 --effect stiction@spool --out /tmp/stiction513
    python examples/stick_slip_landscape.py /tmp/stiction513            # spool stiction: a needle both ways
"""
import json
import sys

import numpy as np

from sims.diagnose.bic_scan import SlowEvaluator
from sims.diagnose.fit import Evaluator
from sims.diagnose.setup import split_parts
from sims.models import get_model

FACTORS = (0.3, 0.5, 0.7, 0.8, 0.9, 0.95, 0.98, 0.99, 0.9975, 1.0, 1.0025, 1.01, 1.02, 1.05, 1.1, 1.2, 1.5)


def main(folder: str) -> None:
    spec = get_model("st_lp")
    setup = spec.diagnosis
    truth = json.load(open(f"{folder}/truth.json"))
    test = setup.read(f"{folder}/test.csv", spec)
    fit_parts, held_parts, _ = split_parts([test.key], 0, lambda: setup.split_single(test, f"{folder}/test.csv"),
                                           setup.warmup_s)
    test.set_parts(fit_parts, held_parts)
    names = spec.table.names
    base = spec.table.build(1, {})[:, 0]
    for name, value in truth["overrides"].items():
        base[names.index(name)] = value
    knob = next(n for n in truth["overrides"] if "breakaway" in n)
    P = np.repeat(base[:, None], len(FACTORS), axis=1)
    P[names.index(knob)] = truth["overrides"][knob] * np.array(FACTORS)
    ev = Evaluator(spec, [test], base)
    raw = ev.residuals(P, "fit")
    slow = SlowEvaluator(ev)
    low = slow.residuals(P, "fit")
    n_raw = int(test.fit_mask.sum())
    lvdt_raw = raw[:, list(test.channels).index("position_m") * n_raw:][:, :n_raw]  # rows are channel after channel
    slow_sd = slow.slow_error(low)["position_m"]
    print(f"{knob}, truth {truth['overrides'][knob]:.4g} N; LVDT: trajectory J | slow error over {slow.window_s:g} s blocks [noise sd]")
    for f, a, b in zip(FACTORS, np.mean(lvdt_raw ** 2, axis=1), slow_sd):
        print(f"  {f:7.4f} x truth: {a:10.2f} | {b:8.2f}")


if __name__ == "__main__":
    main(sys.argv[1])
