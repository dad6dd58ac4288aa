"""The (p_s, relief opening, p1, p2, v) block of the servo's W = I - gamma h A, solved in closed form.

The supply volume is as stiff as the chambers (beta / V = 1e12 Pa/m^3 against the valve conductance)
and the relief valve closes a fast loop around it, so leaving them to the diagonal alone makes the
step unstable at the pressure peaks. The block is sparse (the supply couples to the relief opening
and both chambers, the chambers to the velocity) and is solved with four divisions, factored once
per step for both ROS2 stages.
"""
from ...components._jit import jit


@jit
def block_factor(gh, j, c):
    """Factor the (p_s, x0, p1, p2, v) block of W = I - gh A (A: rhs's j diagonal and c couplings).

    Pattern: row p_s couples to x0, p1, p2; row x0 to p_s; rows p1, p2 to p_s and v; row v to p1, p2.
    x0 is eliminated into the p_s row, p1 and p2 into the p_s and v rows, leaving a 2 x 2 system in
    (p_s, v) solved by Cramer's rule.
    """
    a00 = 1.0 - gh * j[3]
    a01 = -gh * c[0]
    a02 = -gh * c[1]
    a03 = -gh * c[2]
    a10 = -gh * c[3]
    a11 = 1.0 - gh * j[4]
    a20 = -gh * c[4]
    a22 = 1.0 - gh * j[5]
    a24 = -gh * c[5]
    a30 = -gh * c[6]
    a33 = 1.0 - gh * j[6]
    a34 = -gh * c[7]
    a42 = -gh * c[8]
    a43 = -gh * c[9]
    a44 = 1.0 - gh * j[8]
    inv11 = 1.0 / a11
    inv22 = 1.0 / a22
    inv33 = 1.0 / a33
    e01 = a01 * inv11
    f2 = a02 * inv22
    f3 = a03 * inv33
    g2 = a42 * inv22
    g3 = a43 * inv33
    m00 = a00 - e01 * a10 - f2 * a20 - f3 * a30
    m01 = -f2 * a24 - f3 * a34
    m10 = -g2 * a20 - g3 * a30
    m11 = a44 - g2 * a24 - g3 * a34
    idet = 1.0 / (m00 * m11 - m01 * m10)
    return (inv11, inv22, inv33, e01, f2, f3, g2, g3, m00, m01, m10, m11, idet, a10, a20, a24, a30, a34)


@jit
def block_solve(fac, r0, r1, r2, r3, r4):
    """Solve the factored block for the right-hand side (r_ps, r_x0, r_p1, r_p2, r_v)."""
    inv11, inv22, inv33, e01, f2, f3, g2, g3, m00, m01, m10, m11, idet, a10, a20, a24, a30, a34 = fac
    rr0 = r0 - e01 * r1 - f2 * r2 - f3 * r3
    rr4 = r4 - g2 * r2 - g3 * r3
    x_ps = (m11 * rr0 - m01 * rr4) * idet
    x_v = (m00 * rr4 - m10 * rr0) * idet
    return (x_ps, (r1 - a10 * x_ps) * inv11, (r2 - a20 * x_ps - a24 * x_v) * inv22,
            (r3 - a30 * x_ps - a34 * x_v) * inv33, x_v)
