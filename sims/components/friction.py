"""Friction laws of the sliding parts: what a part's equation of motion subtracts, and its partials.

``friction_force``: viscous + Coulomb + break-away (Stribeck) with a regularised sign (no state; every
model uses it today; below the regularisation velocity it is a damper, so a part cannot stick).
``elastoplastic_bristle_rate`` / ``elastoplastic_friction_force``: the same Stribeck curve with a bristle
state that really sticks (Dupont et al. 2002), for a model that adds one state per sliding part
(docs/friction.md); ``bristle_coefficients`` its default parameter rule, ``contaminated_friction_levels``
the contamination mapping.
"""
from ._jit import jit
from .smooth import smooth_sign_given_inverse
from ..parameters import Row


@jit
def friction_force(
    velocity_m_s: float,
    coulomb_n: float,
    breakaway_n: float,
    inv_stribeck_velocity_s_m: float,
    viscous_n_s_m: float,
    inv_smoothing_velocity_s_m: float,
) -> tuple[float, float]:
    """Friction force opposing motion [N] (positive for positive velocity) and dF/dv [N s/m].

    F = (Fc + (Fs - Fc) / (1 + (v / vs)^2)) * sgn_reg(v / v_reg) + sigma v

    The Stribeck curve of Armstrong-Helouvry (Automatica 30, 1994, eq. 3) with
    a Lorentzian instead of the Gaussian decay, assumed because it is the same
    shape (equal at v = 0 and v -> inf, equal slope at 0) and vectorises
    without ``exp``. ``sgn_reg`` is the rational tanh of smooth.smooth_sign;
    the regularisation velocity v_reg sets how stiff the friction is for
    the solver (dF/dv = Fs / v_reg at v = 0). The two velocities are passed
    as reciprocals 1/vs, 1/v_reg [s/m] (precomputed per variant: no division
    in the time loop).
    """
    x = velocity_m_s * inv_smoothing_velocity_s_m
    u = velocity_m_s * inv_stribeck_velocity_s_m
    # One division for both rational terms: 1 / ((1 + u^2) (27 + 9 x^2)).
    lorentz_den = 1.0 + u * u
    sign_den = 27.0 + 9.0 * x * x
    inv_both = 1.0 / (lorentz_den * sign_den)
    lorentz = sign_den * inv_both
    s, ds_dx = smooth_sign_given_inverse(x, lorentz_den * inv_both)
    level = coulomb_n + (breakaway_n - coulomb_n) * lorentz
    dlevel_dv = (breakaway_n - coulomb_n) * (-2.0 * u * lorentz * lorentz) * inv_stribeck_velocity_s_m
    force = level * s + viscous_n_s_m * velocity_m_s
    dforce_dv = level * ds_dx * inv_smoothing_velocity_s_m + dlevel_dv * s + viscous_n_s_m
    return force, dforce_dv


# --- parameter rows (declared once; each model's table gives value, range and source) -----------------
COULOMB_FRICTION = Row("friction_coulomb_n", "N", "Coulomb (sliding) friction")
BREAKAWAY_FRICTION = Row("friction_breakaway_n", "N", "break-away (static) friction, >= Coulomb: stiction")
VISCOUS_FRICTION = Row("viscous_friction_n_s_m", "N s/m", "viscous friction")
STRIBECK_VELOCITY = Row("friction_stribeck_velocity_m_s", "m/s", "Stribeck velocity of the friction law")
SMOOTHING_VELOCITY = Row("friction_smoothing_velocity_m_s", "m/s", "friction regularisation velocity v_reg", "numerics")


# --- friction with a stick state: the elasto-plastic bristle model -----------------------------------------
# Dupont, Hayward, Armstrong & Altpeter, "Single state elastoplastic friction models", IEEE TAC 47(5), 2002,
# sec. III (built on LuGre: Canudas de Wit, Olsson, Astrom & Lischinsky, IEEE TAC 40(3), 1995, sec. 2).
# One state per sliding part, the bristle deflection z [m]; docs/friction.md says why this law, its limits
# and what a model adds to use it. Equation numbers are not quoted: no copy of either paper was at hand to
# check them, so each docstring names the paper's section and writes the equation out.

STRIBECK_LEVEL_FLOOR_N = 1e-9  # g(v) >= this: a lane with zero friction keeps finite numbers (z then ~ 0)


@jit
def elastoplastic_bristle_rate(
    velocity_m_s: float,
    bristle_m: float,
    coulomb_n: float,
    breakaway_n: float,
    inv_stribeck_velocity_s_m: float,
    stiffness_n_m: float,
    elastic_fraction: float,
    inv_loading_velocity_s_m: float,
) -> tuple[float, float, float]:
    """Bristle deflection rate dz/dt [m/s] and its partials d(dz/dt)/dz [1/s], d(dz/dt)/dv [1].

    dz/dt = v - |v| alpha(z, v) sigma0 z / g(v)        (Dupont et al. 2002, sec. III: z' = v (1 - alpha z / z_ss))
    g(v)  = Fc + (Fs - Fc) / (1 + (v / vs)^2)           [N], the Stribeck level of ``friction_force``
    z_ss(v) = sgn(v) g(v) / sigma0                      [m], the steady deflection (LuGre 1995, sec. 2)
    alpha = 0                          if sgn z != sgn v (unloading is elastic),
          = S((r - beta) / (1 - beta)) otherwise, r = sigma0 |z| / g(v) = |z / z_ss(v)|,

    with S the quintic smoothstep (0 below, 1 above, C2) in place of the paper's half sine (same end values,
    zero end slopes, no ``sin`` in the lane loop) and beta = ``elastic_fraction`` (0 <= beta < 1): the part
    of the steady deflection that is purely elastic. Dupont's break-away displacement z_ba is a constant
    that must stay below |z_ss(v)| for every v, i.e. below Fc / sigma0; here it is z_ba(v) = beta |z_ss(v)|,
    which meets that by construction and keeps a part at rest elastic up to beta Fs (not beta Fc): a stuck
    part does not creep under any force that stays below beta Fs, oscillating or not. With Fs = Fc it is
    Dupont's model with a constant z_ba. With beta = 0 and S = 1 it would be LuGre (which creeps).

    The one regularisation: |v| [sgn z = sgn v] = max(w, 0), w = v sgn z, the plastic flow's velocity
    factor, has a kink at v = 0 where a part comes to rest in the plastic band (every stop after sliding:
    r ~ 1 there). An implicit solver's Newton iteration stalls on it (Radau: 24,000 steps in 0.5 s of
    rest). It is replaced by the C2 ramp R(w) = eps P(w / eps), P(u) = u^3 (6 - 8 u + 3 u^2), below eps, w above
    (the quintic with R = R' = R'' = 0 at 0 and R = eps, R' = 1, R'' = 0 at eps), which is still exactly 0 at rest and when unloading
    (no creep is added) and exact for |v| >= eps (the steady Stribeck curve is unchanged there; below eps
    the steady friction is g |v| / R(|v|) > g). eps = 1 / ``inv_loading_velocity`` [m/s]; the results do
    not depend on it (tests/test_friction.py divides it by 10).

    Branch-free: the sign tests and the clamps are selects. Arguments: v [m/s], z [m], Fc, Fs [N],
    1/vs [s/m], sigma0 [N/m], beta [1], 1/eps [s/m].
    """
    u = velocity_m_s * inv_stribeck_velocity_s_m
    den = 1.0 + u * u
    # g = (Fs + Fc u^2) / den; one division gives 1 / g.
    level_times_den = breakaway_n + coulomb_n * u * u
    inv_level = den / max(level_times_den, STRIBECK_LEVEL_FLOOR_N * den)
    phi = stiffness_n_m * inv_level                     # sigma0 / g [1/m]
    ratio = phi * abs(bristle_m)                        # r = |z / z_ss|
    inv_plastic_span = 1.0 / (1.0 - elastic_fraction)
    q = min(max((ratio - elastic_fraction) * inv_plastic_span, 0.0), 1.0)
    # Quintic smoothstep S = q^3 (10 - 15 q + 6 q^2): C2 (a C1 cubic costs more rejected steps of a third-order
    # method at every stick-slip transition).
    s_q = q * q * q * (10.0 + q * (-15.0 + 6.0 * q))
    ds_dr = 30.0 * q * q * (1.0 - q) * (1.0 - q) * inv_plastic_span
    z_sign = 1.0 if bristle_m >= 0.0 else -1.0          # select
    loading_velocity = velocity_m_s * z_sign            # w > 0: loading; <= 0: unloading (elastic)
    eps = 1.0 / inv_loading_velocity_s_m
    w_clamped = min(max(loading_velocity, 0.0), eps)
    # R(w) = eps P(w / eps), P(u) = u^3 (6 - 8 u + 3 u^2) below eps (P = P' = P'' = 0 at 0; P = 1, P' = 1,
    # P'' = 0 at 1: C2), w above.
    u_w = w_clamped * inv_loading_velocity_s_m
    ramp = eps * u_w * u_w * u_w * (6.0 + u_w * (-8.0 + 3.0 * u_w)) + max(loading_velocity - eps, 0.0)
    dramp_dw = u_w * u_w * (18.0 + u_w * (-32.0 + 15.0 * u_w))  # 1 above eps (u_w clamped at 1)
    rate = velocity_m_s - ramp * phi * s_q * bristle_m
    drate_dz = -ramp * phi * (s_q + ratio * ds_dr)
    # g'(v) / g(v) = -(Fs - Fc) 2 u / den^2 / vs / g
    dlevel_over_level = -(breakaway_n - coulomb_n) * 2.0 * u * inv_stribeck_velocity_s_m * inv_level / (den * den)
    drate_dv = 1.0 - ratio * (s_q * dramp_dw - z_sign * ramp * dlevel_over_level * (s_q + ratio * ds_dr))
    return rate, drate_dz, drate_dv


@jit
def elastoplastic_friction_force(
    velocity_m_s: float,
    bristle_m: float,
    rate_m_s: float,
    drate_dz_1_s: float,
    drate_dv: float,
    stiffness_n_m: float,
    damping_n_s_m: float,
    viscous_n_s_m: float,
) -> tuple[float, float, float]:
    """Friction force opposing motion [N] and its partials dF/dz [N/m], dF/dv [N s/m].

    F = sigma0 z + sigma1 dz/dt + sigma2 v     (LuGre, Canudas de Wit et al. 1995, sec. 2, the force
    equation with viscous friction; Dupont et al. 2002, sec. III keep it unchanged)

    ``rate_m_s``, ``drate_dz_1_s``, ``drate_dv`` are ``elastoplastic_bristle_rate``'s three results.
    Arguments: v [m/s], z [m], sigma0 [N/m], sigma1 [N s/m], sigma2 [N s/m]. At steady sliding
    (dz/dt = 0, z = z_ss(v)) F = g(v) sgn v + sigma2 v, the Stribeck curve of ``friction_force``
    without its regularisation.
    """
    force = stiffness_n_m * bristle_m + damping_n_s_m * rate_m_s + viscous_n_s_m * velocity_m_s
    dforce_dz = stiffness_n_m + damping_n_s_m * drate_dz_1_s
    dforce_dv = damping_n_s_m * drate_dv + viscous_n_s_m
    return force, dforce_dz, dforce_dv


@jit
def bristle_coefficients(
    breakaway_n: float, presliding_m: float, damping_ratio: float, mass_kg: float,
) -> tuple[float, float]:
    """Bristle stiffness sigma0 [N/m] and damping sigma1 [N s/m] from physical quantities (the default rule).

    sigma0 = Fs / x_ps: the deflection at break-away is the presliding displacement x_ps [m], a property
    of the contact (Armstrong-Helouvry, Dupont & Canudas de Wit, Automatica 30(7), 1994, sec. 2.1:
    presliding displacements of steel junctions 1-5 um, roughly independent of load, as in Dahl's model).
    Sizing sigma0 from Fs (and not fixing it) keeps x_ps when a fault raises Fs: a silted or stuck spool
    still deflects a few um, not 151x more.
    sigma1 = 2 zeta sqrt(sigma0 m): zeta = 1 damps the bristle-and-part oscillation critically
    (eigenvalues -sqrt(sigma0 / m), double), LuGre 1995's choice of sigma1 ~ sqrt(sigma0 m), sec. 3.
    Arguments: Fs [N], x_ps [m] (> 0), zeta [1], m [kg] (the part's mass, reflected).
    """
    stiffness = breakaway_n / presliding_m
    return stiffness, 2.0 * damping_ratio * (stiffness * mass_kg) ** 0.5


@jit
def contaminated_friction_levels(
    coulomb_n: float, breakaway_n: float, level: float, coulomb_factor: float, breakaway_factor: float,
) -> tuple[float, float]:
    """(Fc, Fs) [N] at contamination level ``level`` (0..1, sims.faults.fault_level): each raised linearly
    to its factor at level 1, Fs kept >= Fc.

    Fc' = Fc (1 + level (k_c - 1)),  Fs' = max(Fs (1 + level (k_s - 1)), Fc')

    Contamination raises static friction more than sliding friction: silt and varnish lodge in the
    clearance while the part dwells and are swept when it slides ("silt lock": Fitch, "Recognizing the
    causes and hazards of silt lock", Machinery Lubrication (Noria): most stiction failures follow a long
    dwell). The factors at level 1 are assumed, because that source (and the others found) is qualitative:
    ``CONTAMINATION_BREAKAWAY_FACTOR_DEFAULT`` = 10 (the project's present contamination_friction_factor,
    "silted spools show 5-20x friction") and ``CONTAMINATION_COULOMB_FACTOR_DEFAULT`` = 2 (sliding through
    a silted clearance: more drag, but the lock is released by motion). Stick-slip needs Fs' > Fc' and a
    falling Stribeck curve: the mapping gives Fs'/Fc' = 5 Fs/Fc at level 1.
    """
    coulomb = coulomb_n * (1.0 + level * (coulomb_factor - 1.0))
    breakaway = max(breakaway_n * (1.0 + level * (breakaway_factor - 1.0)), coulomb)
    return coulomb, breakaway


@jit
def elastoplastic_friction(
    velocity_m_s: float,
    bristle_m: float,
    coulomb_n: float,
    breakaway_n: float,
    inv_stribeck_velocity_s_m: float,
    presliding_m: float,
    damping_ratio: float,
    elastic_fraction: float,
    inv_loading_velocity_s_m: float,
    viscous_n_s_m: float,
    mass_kg: float,
) -> tuple[float, float, float, float, float, float]:
    """One sliding part's elasto-plastic friction from its physical rows: what a model's rhs calls.

    Returns (F [N] opposing motion, dF/dz [N/m], dF/dv [N s/m], dz/dt [m/s], d(dz/dt)/dz [1/s],
    d(dz/dt)/dv [1]): ``bristle_coefficients`` (sigma0 = Fs / x_ps, sigma1 = 2 zeta sqrt(sigma0 m)) at this
    instant's Fs, then ``elastoplastic_bristle_rate`` and ``elastoplastic_friction_force``. A part with
    Fs = 0 has sigma0 = 0 and only its viscous friction.
    """
    stiffness, damping = bristle_coefficients(breakaway_n, presliding_m, damping_ratio, mass_kg)
    rate, drate_dz, drate_dv = elastoplastic_bristle_rate(
        velocity_m_s, bristle_m, coulomb_n, breakaway_n, inv_stribeck_velocity_s_m, stiffness, elastic_fraction,
        inv_loading_velocity_s_m)
    force, dforce_dz, dforce_dv = elastoplastic_friction_force(
        velocity_m_s, bristle_m, rate, drate_dz, drate_dv, stiffness, damping, viscous_n_s_m)
    return force, dforce_dz, dforce_dv, rate, drate_dz, drate_dv


@jit
def discovered_friction_levels(coulomb_n, breakaway_n, extra_n):
    """(Fc, Fs) [N] with a discovery extension's friction term: both raised by -extra_n (extra_n < 0: more
    friction, the sign convention of the other extra forces: + = along the motion), kept >= 0 and Fs >= Fc.

    Why inside the friction law and not an extra force extra_n sgn(v): a sgn(v) needs a smoothing velocity
    at v = 0, a numerical knob the discovered coefficient depended on (a case whose friction was sharper than
    the model's smoothing got two spurious terms besides; docs/diagnosis.md); the elasto-plastic bristle
    carries the level through v = 0 as it carries the packing's own friction. Exactly the physical levels
    with extra_n = 0.
    """
    coulomb = max(coulomb_n - extra_n, 0.0)
    return coulomb, max(breakaway_n - extra_n, coulomb)


CONTAMINATION_BREAKAWAY_FACTOR_DEFAULT = 10.0  # assumed (see contaminated_friction_levels)
CONTAMINATION_COULOMB_FACTOR_DEFAULT = 2.0     # assumed (see contaminated_friction_levels)

# --- parameter rows of the elasto-plastic law (declared once; each model's table gives its numbers) ---------
# Physical parameters, not numerical knobs: sigma0 and sigma1 follow from them (bristle_coefficients), so
# that a fault raising Fs keeps the presliding displacement and the bristle damping ratio.
PRESLIDING_DISPLACEMENT = Row("friction_presliding_displacement_m", "m",
                              "bristle deflection at break-away x_ps (sigma0 = Fs / x_ps); 1-5 um for steel junctions")
BRISTLE_DAMPING_RATIO = Row("friction_bristle_damping_ratio", "1",
                            "bristle damping ratio zeta with the part's mass (sigma1 = 2 zeta sqrt(sigma0 m)); 1 = critical")
ELASTIC_FRACTION = Row("friction_elastic_fraction", "1",
                       "part of the steady bristle deflection that is purely elastic (Dupont's z_ba / |z_ss|), < 1")
LOADING_VELOCITY = Row("friction_loading_velocity_m_s", "m/s",
                       "C2 rounding of the plastic flow's start at v = 0 (no creep at rest); results independent of it",
                       "numerics")
CONTAMINATION_BREAKAWAY_FACTOR = Row("contamination_breakaway_factor", "1",
                                     "break-away (static) friction multiplier at contamination severity 1", "fault")
CONTAMINATION_COULOMB_FACTOR = Row("contamination_coulomb_factor", "1",
                                   "Coulomb (sliding) friction multiplier at contamination severity 1", "fault")
