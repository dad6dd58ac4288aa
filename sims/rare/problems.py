"""Reference rare-event problems with independently computed probabilities (tests and benchmarks/rare.py).

Each problem is a vectorised limit state of standard normal inputs (failure where g <= 0) and its
exact probability, from a closed form or a one-dimensional quadrature (scipy.integrate.quad) that
does not share any code with the estimators.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np
from scipy import integrate, stats


@dataclass(frozen=True)
class Problem:
    name: str
    dim: int
    limit_state: Callable[[np.ndarray], np.ndarray]
    probability: float  # exact, computed independently of sims.rare
    form_probability: float  # Phi(-beta) at the design point, to show where FORM is wrong
    source: str


def linear(dim: int, beta: float = 5.0) -> Problem:
    """g(u) = beta - sum(u) / sqrt(dim): a hyperplane at distance beta, P = Phi(-beta) exactly in any dimension.

    Papaioannou et al. (2015) Sect. 6.1 (there at beta = 3.5); here at beta = 5 (P = 2.87e-7).
    """
    def g(u: np.ndarray) -> np.ndarray:
        return beta - u.sum(axis=1) / math.sqrt(u.shape[1])
    p = float(stats.norm.cdf(-beta))
    return Problem(f"linear_{dim}d", dim, g, p, p, "Papaioannou et al. 2015 Sect. 6.1, beta = 5")


def series_four_branch(k: float = 7.0) -> Problem:
    """The four-branch series system (Waarts 2000, also Au & Beck 1999, Schueremans & Van Gemert 2005):

    g = min(3 + 0.1 (u1 - u2)^2 -+ (u1 + u2)/sqrt(2), +-(u1 - u2) + k/sqrt(2)), k = 7 (Waarts: 2.22e-3).
    Exact: in the rotated normals s = (u1 + u2)/sqrt(2), t = (u1 - u2)/sqrt(2) the safe set is
    |t| < k/2 and |s| < 3 + 0.2 t^2, so P = 1 - integral over |t| < k/2 of phi(t) (1 - 2 Phi(-(3 + 0.2 t^2))).
    """
    c = k / math.sqrt(2.0)

    def g(u: np.ndarray) -> np.ndarray:
        d, s = u[:, 0] - u[:, 1], (u[:, 0] + u[:, 1]) / math.sqrt(2.0)
        return np.minimum.reduce([3 + 0.1 * d * d - s, 3 + 0.1 * d * d + s, d + c, -d + c])
    safe, _ = integrate.quad(lambda t: stats.norm.pdf(t) * (1 - 2 * stats.norm.cdf(-(3 + 0.2 * t * t))), -k / 2, k / 2,
                             epsabs=1e-14, epsrel=1e-12)
    return Problem("series_four_branch", 2, g, 1.0 - safe, float(stats.norm.cdf(-3.0)),
                   "Waarts 2000 (PhD thesis, TU Delft), k = 7; exact by quadrature")


def two_opposite_planes(beta_1: float = 4.0, beta_2: float = 4.3, dim: int = 2) -> Problem:
    """Two disjoint failure regions on opposite sides: u1 >= beta_1 or u1 <= -beta_2, P = Phi(-beta_1) + Phi(-beta_2).

    The multiple-design-point situation of Der Kiureghian & Dakessian (1998, Structural Safety 20):
    FORM sees only the nearer region (Phi(-4) = 3.2e-5 against 4.0e-5).
    """
    def g(u: np.ndarray) -> np.ndarray:
        return np.minimum(beta_1 - u[:, 0], beta_2 + u[:, 0])
    return Problem("two_opposite_planes", dim, g, float(stats.norm.cdf(-beta_1) + stats.norm.cdf(-beta_2)),
                   float(stats.norm.cdf(-beta_1)), "Der Kiureghian & Dakessian 1998 (multiple design points)")


def paraboloid(dim: int = 10, beta: float = 5.0, curvature: float = 0.1) -> Problem:
    """g = beta - u_dim - (kappa / 2) sum_{i < dim} u_i^2: FORM badly wrong (Breitung 1984, J. Eng. Mech. 110(3)).

    The design point is u = beta e_dim (kappa beta < 1), FORM gives Phi(-beta) = 2.9e-7; Breitung's
    asymptotic factor prod (1 - beta kappa)^(-1/2) = 22.6 hints how far off that is. Exact: with
    X = sum_{i < dim} u_i^2 ~ chi^2(dim - 1), P = E[Phi(kappa X / 2 - beta)], one quadrature.
    """
    def g(u: np.ndarray) -> np.ndarray:
        return beta - u[:, -1] - 0.5 * curvature * np.sum(u[:, :-1] ** 2, axis=1)
    chi2 = stats.chi2(dim - 1)
    p, _ = integrate.quad(lambda x: chi2.pdf(x) * stats.norm.cdf(0.5 * curvature * x - beta), 0, np.inf,
                          epsabs=1e-16, epsrel=1e-12, limit=200)
    return Problem(f"paraboloid_{dim}d", dim, g, p, float(stats.norm.cdf(-beta)),
                   "Breitung 1984 (asymptotic SORM), kappa = 0.1, beta = 5; exact by quadrature")


def reference_problems() -> list[Problem]:
    return [linear(10), linear(100), series_four_branch(), two_opposite_planes(), paraboloid()]
