"""Linearly implicit two-stage Rosenbrock-W method ROS2 (Verwer et al. 1999).

J. G. Verwer, E. J. Spee, J. G. Blom, W. Hundsdorfer, "A second-order
Rosenbrock method applied to photochemical dispersion problems", SIAM J.
Sci. Comput. 20(4), 1999, 1456-1480, eq. (2.2):

    W = I - gamma h A,  gamma = 1 + 1/sqrt(2)
    W k1 = f(t_n, y_n)
    W k2 = f(t_n + h, y_n + h k1) - 2 k1
    y_n+1 = y_n + 3/2 h k1 + 1/2 h k2

It is second order for *any* matrix A (a W-method), so A may be a cheap
approximation of the Jacobian. Here A is its diagonal: the chamber-pressure
self-coupling through the orifices, the friction and end-stop damping, the
cavitation floor and the first-order lags, which are the stiff modes of a
hydraulic actuator; W is then diagonal and "solving" is one multiply per
state. For the hydraulic resonance, the pressure-velocity coupling of the
two chambers and the piston (p1, p2, v) is kept in A too: that 3 x 3 block is
an arrowhead matrix, solved in closed form (``arrowhead_solve``) with the
same number of divisions as a diagonal. Without it the step is limited by
the hydraulic natural frequency (measured on st_lp: unstable at 5e-4 s,
stable at 2e-4 s); with it, by accuracy.
"""
GAMMA = 1.0 + 2.0 ** -0.5


from ..components._jit import jit


@jit
def arrowhead_solve(inv_a1, inv_a2, a3, w13, w23, w31, w32, r1, r2, r3):
    """Solve [[a1, 0, w13], [0, a2, w23], [w31, w32, a3]] x = r in closed form.

    Eliminating x1 = (r1 - w13 x3) / a1 and x2 = (r2 - w23 x3) / a2 from the
    last row gives x3 = (r3 - w31 r1/a1 - w32 r2/a2) / (a3 - w31 w13/a1 - w32 w23/a2).
    """
    x3 = (r3 - w31 * r1 * inv_a1 - w32 * r2 * inv_a2) / (a3 - w31 * w13 * inv_a1 - w32 * w23 * inv_a2)
    return (r1 - w13 * x3) * inv_a1, (r2 - w23 * x3) * inv_a2, x3


@jit
def arrowhead3_solve(ia1, ia2, ia3, ah, w1h, w2h, w3h, wh1, wh2, wh3, r1, r2, r3, rh):
    """Solve the arrowhead system [[a1,0,0,w1h],[0,a2,0,w2h],[0,0,a3,w3h],[wh1,wh2,wh3,ah]] x = r.

    ``arrowhead_solve`` with a third spoke: the hub (last unknown) is a velocity, the spokes e.g. the two
    chamber pressures and a bristle deflection or a lift; ia_i = 1 / a_i. Eliminating the spokes gives the
    hub in closed form, x_h = (r_h - sum wh_i r_i / a_i) / (a_h - sum wh_i w_ih / a_i).
    """
    xh = (rh - wh1 * r1 * ia1 - wh2 * r2 * ia2 - wh3 * r3 * ia3) / (ah - wh1 * w1h * ia1 - wh2 * w2h * ia2 - wh3 * w3h * ia3)
    return (r1 - w1h * xh) * ia1, (r2 - w2h * xh) * ia2, (r3 - w3h * xh) * ia3, xh


@jit
def block2_solve(a, b, c, d, r1, r2):
    """Solve [[a, b], [c, d]] x = r in closed form (Cramer): a part's (velocity, bristle) block."""
    inv_det = 1.0 / (a * d - b * c)
    return (d * r1 - b * r2) * inv_det, (a * r2 - c * r1) * inv_det
