"""The elasto-plastic friction law with a stick state (sims.components.friction, docs/friction.md).

Each expectation is independent of the code under test: a closed form (the Stribeck curve, the presliding
displacement F / sigma0), a quadrature of the plastic presliding, finite differences for the Jacobian, and
scipy's Radau on the law's own equations at two tolerances. The parameters are st_lp's spool at spool
sticking severity 1 (0.2 kg, Fc 1 N, Fs 151 N) unless a test says otherwise.
"""
import math

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp

from sims.components.friction import (
    bristle_coefficients, contaminated_friction_levels, elastoplastic_bristle_rate, elastoplastic_friction_force,
)
from sims.core.rosenbrock import ROS34PW2

MASS_KG = 0.2
COULOMB_N = 1.0
BREAKAWAY_N = 151.0
STRIBECK_M_S = 5e-3
VISCOUS_N_S_M = 90.0             # st_lp spool_damping_n_s_m
PRESLIDING_M = 2e-6
DAMPING_RATIO = 1.0
ELASTIC_FRACTION = 0.8
LOADING_M_S = 1e-6               # eps of the plastic flow's C2 start (friction_loading_velocity_m_s)
SIGMA0, SIGMA1 = bristle_coefficients(BREAKAWAY_N, PRESLIDING_M, DAMPING_RATIO, MASS_KG)


def level(v, coulomb=COULOMB_N, breakaway=BREAKAWAY_N):
    """The Stribeck level g(v) [N], written out here (not taken from the code)."""
    return coulomb + (breakaway - coulomb) / (1.0 + (v / STRIBECK_M_S) ** 2)


def law(v, z, coulomb=COULOMB_N, breakaway=BREAKAWAY_N, sigma0=SIGMA0, sigma1=SIGMA1, beta=ELASTIC_FRACTION,
        eps=LOADING_M_S):
    rate, drz, drv = elastoplastic_bristle_rate(v, z, coulomb, breakaway, 1.0 / STRIBECK_M_S, sigma0, beta, 1.0 / eps)
    force, dfz, dfv = elastoplastic_friction_force(v, z, rate, drz, drv, sigma0, sigma1, VISCOUS_N_S_M)
    return rate, force, (drz, drv, dfz, dfv)


def part_on_friction(applied_force, mass=MASS_KG, **kw):
    """A mass on the friction law pushed by applied_force(t) [N]; state (x, v, z), and its exact Jacobian."""
    def f(t, s):
        x, v, z = s
        rate, force, _ = law(v, z, **kw)
        return [v, (applied_force(t) - force) / mass, rate]

    def jac(t, s):
        _x, v, z = s
        _rate, _force, (drz, drv, dfz, dfv) = law(v, z, **kw)
        return [[0.0, 1.0, 0.0], [0.0, -dfv / mass, -dfz / mass], [0.0, drv, drz]]
    return f, jac


def radau(applied_force, t_end, rtol, max_step=np.inf, events=None, **kw):
    f, jac = part_on_friction(applied_force, **kw)
    scale = np.array([PRESLIDING_M, 1e-3, PRESLIDING_M])
    return solve_ivp(f, (0.0, t_end), [0.0, 0.0, 0.0], method="Radau", rtol=rtol, atol=rtol * scale, jac=jac,
                     dense_output=True, max_step=max_step, events=events)


# --- steady sliding: the Stribeck curve exactly ----------------------------------------------------------

@pytest.mark.parametrize("v", [-0.3, -0.02, -4e-3, -1e-4, 1e-6, 1e-5, 2e-4, 5e-3, 0.05, 0.5])
def test_steady_sliding_is_the_stribeck_curve(v):
    """At constant v the bristle settles at z_ss = sgn(v) g(v) / sigma0 and F = g(v) sgn v + sigma2 v."""
    z_ss = math.copysign(level(v), v) / SIGMA0
    rate, force, _ = law(v, z_ss)
    assert abs(rate) <= 1e-12 * abs(v)
    assert force == pytest.approx(math.copysign(level(v), v) + VISCOUS_N_S_M * v, rel=1e-12)
    # ... and it is reached from rest: integrate z' at this v for 60 relaxation lengths x_ps / |v|.
    t_end = 60.0 * PRESLIDING_M / abs(v)
    sol = solve_ivp(lambda t, z: [law(v, z[0])[0]], (0.0, t_end), [0.0], method="Radau", rtol=1e-12, atol=1e-20)
    assert law(v, sol.y[0, -1])[1] == pytest.approx(math.copysign(level(v), v) + VISCOUS_N_S_M * v, rel=1e-9)


# --- stick: no creep below break-away ------------------------------------------------------------------

def test_constant_force_below_the_elastic_limit_deflects_f_over_sigma0_and_stays():
    """F = 0.7 Fs (< beta Fs), applied over 10 ms (the I/H lag's order): purely elastic, critically damped,
    so x rises monotonically to F / sigma0. (A force applied faster than x_ps / vs = 0.4 ms drives presliding
    velocities past vs, where g(v) falls: the limit docs/friction.md states, measured in the next test.)"""
    force = 0.7 * BREAKAWAY_N
    sol = radau(lambda t: force * min(t / 0.01, 1.0), 2.0, 1e-10, max_step=0.002)
    x = sol.y[0]
    assert x.max() <= force / SIGMA0 * (1.0 + 1e-6)
    assert x[-1] == pytest.approx(force / SIGMA0, rel=1e-6)
    assert abs(sol.y[1, -1]) < 1e-9


@pytest.mark.parametrize("rise_s, slips", [(1e-2, False), (2e-3, False), (1e-4, True), (0.0, True)])
def test_a_force_applied_faster_than_the_presliding_time_breaks_away_early(rise_s, slips):
    """The limit (shared with LuGre and Dupont's law): 0.7 Fs applied within rise_s; the critically damped
    presliding peaks at v ~ F / (sigma0 rise) (or x_ps omega / e for a step), past vs the level g(v) drops
    toward Fc, and the part slips below Fs."""
    force = 0.7 * BREAKAWAY_N
    applied = (lambda t: force) if rise_s == 0.0 else (lambda t: force * min(t / rise_s, 1.0))
    sol = radau(applied, 0.2, 1e-10, max_step=1e-3)
    assert (abs(sol.y[0, -1]) > 10.0 * PRESLIDING_M) == slips


def plastic_presliding(force, beta=ELASTIC_FRACTION):
    """Rest position under a constant force in the plastic range, by quadrature (the hand value).

    At v -> 0+ (loading, g = Fs): dx = dz / (1 - alpha(r) r), r = sigma0 z / Fs, and at rest sigma0 z = F.
    alpha is the smoothstep written out again here.
    """
    def alpha(r):
        q = min(max((r - beta) / (1.0 - beta), 0.0), 1.0)
        return q ** 3 * (10.0 - 15.0 * q + 6.0 * q * q)  # quintic smoothstep
    z_end = force / SIGMA0
    x, _err = quad(lambda z: 1.0 / (1.0 - alpha(SIGMA0 * z / BREAKAWAY_N) * SIGMA0 * z / BREAKAWAY_N), 0.0, z_end,
                   points=[beta * BREAKAWAY_N / SIGMA0], epsabs=1e-18, epsrel=1e-12)
    return x


def test_constant_force_in_the_plastic_range_stops_at_the_hand_presliding():
    """F = 0.95 Fs: beyond the elastic limit the part slips plastically, but stops at the quadrature's x."""
    force = 0.95 * BREAKAWAY_N
    # slow application (quasi-static, as the quadrature assumes): a 0.5 s ramp, then held
    sol = radau(lambda t: force * min(t / 0.5, 1.0), 3.0, 1e-10, max_step=0.01)
    expected = plastic_presliding(force)
    assert expected > 1.05 * force / SIGMA0          # really plastic
    assert sol.y[0, -1] == pytest.approx(expected, rel=2e-3)
    assert abs(sol.y[0, -1] - sol.sol(2.0)[0]) < 1e-6 * PRESLIDING_M   # at rest: no creep in the last second


def oscillating(bias, amplitude, frequency_hz):
    """bias (applied over 10 ms) + amplitude sin(2 pi f t) [N]"""
    return lambda t: bias * min(t / 0.01, 1.0) + amplitude * math.sin(2.0 * math.pi * frequency_hz * t)


PERIODS = 40


def test_oscillating_force_below_the_elastic_limit_does_not_drift():
    """0.3 Fs + 0.45 Fs sin(2 pi t) (peak 0.75 Fs < beta Fs), 40 periods: x = F(t) / sigma0 quasi-statically,
    the same at the end of every period (no ratcheting)."""
    applied = oscillating(0.3 * BREAKAWAY_N, 0.45 * BREAKAWAY_N, 1.0)
    sol = radau(applied, float(PERIODS), 1e-10, max_step=0.02)
    ends = sol.sol(np.arange(1.0, PERIODS + 1.0))[0]
    hand = applied(1.0) / SIGMA0
    assert np.all(np.abs(ends - hand) < 1e-3 * PRESLIDING_M)
    t = np.linspace(1.0, PERIODS, 3901)
    assert np.max(np.abs(sol.sol(t)[0] - np.array([applied(s) for s in t]) / SIGMA0)) < 1e-3 * PRESLIDING_M


def lugre_drift_per_period(bias, amplitude):
    """The same part and force on LuGre (z' = v - sigma0 |v| z / g(v), eq. written here) : x drift per period."""
    def f(t, s):
        x, v, z = s
        rate = v - SIGMA0 * abs(v) * z / level(v)
        force = SIGMA0 * z + SIGMA1 * rate + VISCOUS_N_S_M * v
        return [v, (bias + amplitude * math.sin(2.0 * math.pi * t) - force) / MASS_KG, rate]
    sol = solve_ivp(f, (0.0, 11.0), [0.0, 0.0, 0.0], method="Radau", rtol=1e-10,
                    atol=1e-10 * np.array([PRESLIDING_M, 1e-3, PRESLIDING_M]), dense_output=True, max_step=0.02)
    return (sol.sol(11.0)[0] - sol.sol(1.0)[0]) / 10.0


def test_lugre_drifts_where_the_elastoplastic_law_does_not():
    """Why not LuGre: under the same force it creeps every period (the number docs/friction.md quotes)."""
    drift = lugre_drift_per_period(0.3 * BREAKAWAY_N, 0.45 * BREAKAWAY_N)
    print(f"LuGre drift per period: {drift / PRESLIDING_M:.3g} x_ps")
    assert drift > 1e-2 * PRESLIDING_M


# --- break-away ----------------------------------------------------------------------------------------

RAMP_N_S = 100.0  # dF/dt: Fs is reached in 1.5 s


def breakaway_force(rtol, beta=ELASTIC_FRACTION, eps=LOADING_M_S):
    """Applied force when the part has moved 10 x_ps (gross sliding) under F = RAMP_N_S t."""
    gross = lambda t, s: s[0] - 10.0 * PRESLIDING_M
    gross.terminal = True
    sol = radau(lambda t: RAMP_N_S * t, 3.0, rtol, max_step=0.01, events=gross, beta=beta, eps=eps)
    assert sol.t_events[0].size == 1
    return RAMP_N_S * sol.t_events[0][0]


def test_breakaway_when_the_ramp_reaches_fs():
    """Hand calculation: quasi-static equilibrium exists while F < sigma0 z_ss(0) = Fs; then the Stribeck
    drop (Fs -> Fc) accelerates the part away. Tolerance 1 % of Fs: quasi-statically the part has crept
    10 x_ps only at 0.99999 Fs (the quadrature plastic_presliding), but near Fs its plastic creep under the
    100 N/s ramp reaches a tenth of vs, where g(v) is already 1 % below Fs (measured: 150.2 N)."""
    assert breakaway_force(1e-10) == pytest.approx(BREAKAWAY_N, rel=1e-2)


# --- the Jacobian entries ------------------------------------------------------------------------------

def test_partials_match_finite_differences():
    rng = np.random.default_rng(16)
    checked = 0
    for _ in range(400):
        v = float(rng.choice([-1, 1]) * 10.0 ** rng.uniform(-6, -0.5))
        z = float(rng.uniform(-1.2, 1.2) * level(v) / SIGMA0)
        r = SIGMA0 * abs(z) / level(v)
        q = (r - ELASTIC_FRACTION) / (1 - ELASTIC_FRACTION)
        if min(abs(q), abs(q - 1.0)) < 1e-3:
            continue   # smoothstep's clamp: C2 but not C3, central differences straddle it
        _rate, _force, (drz, drv, dfz, dfv) = law(v, z)
        hz = 1e-6 * min(PRESLIDING_M, (1.0 - ELASTIC_FRACTION) * level(v) / SIGMA0)  # << the plastic band in z
        hv = 1e-7 * abs(v)
        rz = [law(v, z + e)[0] for e in (hz, -hz)]
        fz = [law(v, z + e)[1] for e in (hz, -hz)]
        rv = [law(v + e, z)[0] for e in (hv, -hv)]
        hf = 1e-4 * abs(v)   # F carries sigma0 z ~ 100 N: its rounding (1e-14 N) needs a larger step
        fv = [law(v + e, z)[1] for e in (hf, -hf)]
        scale_rz = abs(v) * SIGMA0 / level(v) + 1e-30
        assert drz == pytest.approx((rz[0] - rz[1]) / (2 * hz), rel=1e-5, abs=1e-6 * scale_rz)
        assert drv == pytest.approx((rv[0] - rv[1]) / (2 * hv), rel=1e-5, abs=1e-6)
        assert dfz == pytest.approx((fz[0] - fz[1]) / (2 * hz), rel=1e-5, abs=1e-6 * SIGMA1 * scale_rz)
        assert dfv == pytest.approx((fv[0] - fv[1]) / (2 * hf), rel=1e-5, abs=1e-6 * SIGMA1)
        checked += 1
    assert checked > 300


def test_elastic_partials_are_a_spring_and_damper():
    """In the elastic range dz/dt = v: d/dz = 0, d/dv = 1, dF/dz = sigma0, dF/dv = sigma1 + sigma2."""
    _rate, _force, (drz, drv, dfz, dfv) = law(1e-4, 0.5 * PRESLIDING_M)
    assert (drz, drv) == (0.0, 1.0)
    assert dfz == SIGMA0 and dfv == pytest.approx(SIGMA1 + VISCOUS_N_S_M, rel=1e-15)


# --- independence from numerics ------------------------------------------------------------------------

@pytest.mark.parametrize("rtol, eps", [(1e-12, LOADING_M_S), (1e-10, LOADING_M_S / 10.0)],
                         ids=["rtol 100x tighter", "eps / 10"])
def test_stick_and_breakaway_do_not_depend_on_numerics(rtol, eps):
    """Against rtol 1e-10 and the default eps: tolerance 100x tighter, or the one regularisation (the C1
    start of the plastic flow, friction_loading_velocity_m_s) divided by 10, changes the stick position, the
    plastic rest position and the break-away by < 0.1 % of x_ps (of sigma0 x_ps = Fs for the force)."""
    applied = oscillating(0.3 * BREAKAWAY_N, 0.45 * BREAKAWAY_N, 1.0)
    t = np.linspace(0.0, 10.0, 1001)
    base = radau(applied, 10.0, 1e-10, max_step=0.02).sol(t)[0]
    other = radau(applied, 10.0, rtol, max_step=0.02, eps=eps).sol(t)[0]
    assert np.max(np.abs(base - other)) < 1e-3 * PRESLIDING_M
    hold = lambda s: 0.95 * BREAKAWAY_N * min(s / 0.5, 1.0)
    held = radau(hold, 3.0, 1e-10, max_step=0.01).y[0, -1], radau(hold, 3.0, rtol, max_step=0.01, eps=eps).y[0, -1]
    assert abs(held[0] - held[1]) < 1e-3 * PRESLIDING_M
    assert abs(breakaway_force(1e-10) - breakaway_force(rtol, eps=eps)) < 1e-3 * BREAKAWAY_N


# --- contamination mapping -----------------------------------------------------------------------------

def test_contamination_raises_breakaway_more_than_coulomb():
    fc, fs = contaminated_friction_levels(150.0, 150.0, 1.0, 2.0, 10.0)
    assert (fc, fs) == (300.0, 1500.0)
    assert contaminated_friction_levels(150.0, 150.0, 0.0, 2.0, 10.0) == (150.0, 150.0)
    assert contaminated_friction_levels(150.0, 150.0, 0.5, 2.0, 10.0) == (225.0, 825.0)
    assert contaminated_friction_levels(10.0, 10.0, 1.0, 5.0, 1.0) == (50.0, 50.0)   # Fs never below Fc


# --- what the bristle state asks of the integrator (docs/friction.md) --------------------------------------

def ros34pw2_steps(f, jac_approx, y0, t_end, scale, tol=5e-6, max_steps=60_000):
    """Accepted and rejected steps of ROS34PW2 with the kernels' error control (sims.core.stepping:
    RMS norm against atol x scale + rtol |y|, factor 0.9 err^-1/3 in [0.2, 5], h <= 20 ms)."""
    T = ROS34PW2.transformed()
    g = ROS34PW2.gamma
    y, t, h = np.array(y0, float), 0.0, 1e-5
    accepted = rejected = 0
    while t < t_end and accepted + rejected < max_steps:
        h = min(h, t_end - t, 0.02)
        A = jac_approx(t, y)
        W = np.eye(len(y)) - g * h * A
        u = []
        for i in range(4):
            yi = y + sum(T["a"][i, j] * u[j] for j in range(i))
            rhs_i = g * h * np.asarray(f(t + T["times"][i] * h, yi)) + g * sum(T["c"][i, j] * u[j] for j in range(i))
            u.append(np.linalg.solve(W, rhs_i))
        y1 = y + sum(T["m"][i] * u[i] for i in range(4))
        err_vec = sum(T["e"][i] * u[i] for i in range(4))
        err = math.sqrt(np.mean((err_vec / (tol * scale + tol * np.abs(y1))) ** 2))
        if err <= 1.0 and np.all(np.isfinite(y1)):
            y, t = y1, t + h
            accepted += 1
        else:
            rejected += 1
        h *= min(5.0, max(0.2, 0.9 * (err if np.isfinite(err) and err > 0 else 1e-10) ** (-1.0 / 3.0)))
    return accepted, rejected, t


STICK_SLIP_END_S = 1.0


def stick_slip_force(t):
    """Held at 0.5 Fs, raised past Fs (slip), dropped to 0.3 Fs (sticks again), held to 1 s."""
    return BREAKAWAY_N * (0.5 + 0.8 * min(max((t - 0.1) / 0.05, 0.0), 1.0) - 1.0 * min(max((t - 0.2) / 0.01, 0.0), 1.0))


def test_the_bristle_block_must_be_in_w():
    """With the (v, z) coupling in W the steps follow accuracy; with the diagonal only, the bristle mode
    sqrt(sigma0 / m) limits them (the numbers are in docs/friction.md)."""
    f, jac = part_on_friction(stick_slip_force)
    scale = np.array([1e-2, 1e-1, 1e-6])

    def block(t, s):
        return np.array(jac(t, s))

    def diagonal(t, s):
        return np.diag(np.diag(np.array(jac(t, s))))
    with_block = ros34pw2_steps(f, block, [0.0, 0.0, 0.0], STICK_SLIP_END_S, scale)
    diagonal_only = ros34pw2_steps(f, diagonal, [0.0, 0.0, 0.0], STICK_SLIP_END_S, scale)
    print(f"steps (accepted, rejected, t reached): with the (v, z) block {with_block}, diagonal only {diagonal_only}")
    assert with_block[2] == pytest.approx(STICK_SLIP_END_S) and with_block[0] < 2000
    assert diagonal_only[0] + diagonal_only[1] > 5 * (with_block[0] + with_block[1])
