"""Lever between actuator rod and valve guide, as a torque balance about its fulcrum."""
from ._jit import jit


@jit
def lever_reflected_mass(
    rod_side_mass_kg: float, lever_inertia_kg_m2: float, guide_mass_kg: float, rod_arm_m: float, valve_arm_m: float
) -> float:
    """Mass of all moving parts as seen at the actuator rod [kg].

    Seed 000 eq. 2: M_0 + M_in + (G - O) x R_in = 0 about the fulcrum O. With
    small rotations theta = y / a (rod arm a, valve arm b), the inertia torque
    J theta'' and the guide's inertia force m_g b theta'' reflect to the rod as
    M = m_rod + J / a^2 + m_g (b / a)^2.
    """
    ratio = valve_arm_m / rod_arm_m
    return rod_side_mass_kg + lever_inertia_kg_m2 / (rod_arm_m * rod_arm_m) + guide_mass_kg * ratio * ratio


@jit
def lever_reflected_weight(
    rod_side_mass_kg: float,
    lever_mass_kg: float,
    lever_cog_arm_m: float,
    guide_mass_kg: float,
    rod_arm_m: float,
    valve_arm_m: float,
    gravity_m_s2: float,
) -> float:
    """Weight of the moving parts as a force at the rod, opposing opening [N].

    The (G - O) x m g term of seed 000 eq. 2: the lever's weight acts at its
    centre of gravity G at distance c from the fulcrum, the guide's at b:
    W = g (m_rod + m_lever c / a + m_g b / a).
    """
    return gravity_m_s2 * (
        rod_side_mass_kg + lever_mass_kg * lever_cog_arm_m / rod_arm_m + guide_mass_kg * valve_arm_m / rod_arm_m
    )


@jit
def backlash_driven_position(drive_position_m: float, play_m: float, contact_side: float) -> float:
    """Position of the driven side of a joint with play, in the drive's coordinate [m].

    Backlash (Nordin & Gutman, "Controlling mechanical systems with backlash - a survey", Automatica 38,
    2002, sec. 2, the dead-zone model): the relative displacement x_d = x_drive - x_driven of the two
    sides moves freely within a gap of total width b = 2 alpha, and force passes only at its ends,
    F = k D(x_d) with the dead zone D(x) = x - alpha sgn(x) for |x| > alpha, 0 within. The gap is centred
    on the rigged relative position x_d = 0: a tight joint rigged, then its pin and bore worn evenly to a
    play b. While the driven side's load holds one flank closed (rigid contact, k -> infinity), the
    driven side follows the drive at a fixed distance alpha:

        x_driven = x_drive - (b / 2) s     [m]

    with s = +1 when the driven side's load presses it against the drive's closing flank (in st_lp: the
    lever rests on the rod pin, its weight and the fail-safe spring pushing down) and s = -1 when the load
    pulls it the other way. Crossing the gap (free flight, the impact at the far flank) is not modelled:
    the contact side s is the caller's, constant while the load keeps its sign.
    """
    return drive_position_m - 0.5 * play_m * contact_side
