"""``camless``: hydraulic valve actuators on a one- or four-cylinder camless engine (seed 001).

Engine: cylinder pressure from seed 001 Table 1 (bilinear in crank angle and
throttle), piston force (eq. 1), slider-crank torque (eq. 2), crankshaft
inertia, friction and load (speed is a state), firing order 1-3-4-2.
Per engine valve (intake and exhaust of each cylinder): 4/3 directional
valve with its response time -> double-acting cylinder (eqs. 4-7) -> valve
with return spring and preload (eq. 3), switched open-loop from the measured
crank angle. The integration is the shared block loop's (sims.core.block_loop), one lane per
(variant, actuator): hooks.py and model.py.
"""
from ..registry import declare_model
from . import metrics, model, profiles

MODEL = declare_model(
    __name__,
    description="camless engine: hydraulic valve actuators on a 1- or 4-cylinder SI engine (seed 001)",
    default_dt_s=1e-5,
    # rtol = atol: the loosest tolerance at which the faulted population is within 0.1 % of stroke (60 of 60,
    # worst 0.075 %; 0.063 % at 3e-5; at 1e-4 18 of 60, worst 0.22 %: tests/test_accuracy.py, docs/models/camless.md)
    default_tolerance=5e-5,
    # The run-time estimate of sims.guards, which counts 500 steps per simulated second under error control:
    # 4.98 ms per variant of the 0.122 s full-throttle test at 3e-5 (python -m benchmarks.camless_speed; 3.6 ms at 5e-5)
    # is 1.2e4 of those a second: kept, an estimate errs on the long side.
    variant_steps_per_s=1.2e4,
    metrics=metrics.METRICS,
    profiles=profiles,
    stroke_parameter="stroke_m",
    metric_settings=metrics.metric_settings,
    metric_applicable=metrics.metric_applicable,
    run_kernel=model.run_kernel,
    solve_reference=model.solve_reference,
)
