"""Sleeping particles: the thresholds of the opt-in mode in which resting particles are not integrated.

A particle falls asleep after `steps` consecutive steps in which, at the full step,

- its speed |v| (plus r |omega| with rotation) is below `speed_m_s`,
- its net acceleration, the force (contacts, walls, buoyant weight, fluid) averaged over the last two
  steps plus the drag c (u_f - v), over its mass, is below `acceleration_m_s2`,
- the change of that two-step mean force from one step to the next, over its mass, is below
  `force_change_m_s2`.

The two-step mean is the measure because the Coulomb friction of the thesis (Eq. 26) has no static
branch: a particle at rest under it is held by a friction force that flips sign every step (the period-2
chatter of velocity Verlet), so the force of one step is of the order mu F_n while the mean of two
consecutive steps is the resting balance.

A sleeper is not integrated: its velocity (and angular velocity) is zero and its position frozen; the
contact kernel skips pairs of two sleepers, whose last computed force and couple stay in the pair's slot,
and its own total force is not recomputed. A pair with one sleeper is computed every step, so an awake
neighbour always feels the sleeper through the full contact law (Newton's third law holds in every
computed pair; the force on the sleeper is not applied, it does not move). A sleeper wakes, with zero
velocity, when

- the normal spring force s K overlap of a pair with an awake neighbour (the load the contact carries; not
  the dashpot, which follows the neighbour's velocity jitter) differs from the one the pair had when it was
  last computed with both awake (an impact, a neighbour moving away or shrinking) by more than
  `wake_acceleration_m_s2` times the sleeper's mass,
- its external force (buoyant weight, fluid force, drag pull c u_f) differs from the one it fell asleep
  with by more than `wake_acceleration_m_s2` times its mass,
- its mass or radius differs from the ones it fell asleep with (melting, shrinking),
- a neighbour-list rebuild adds a pair of it or drops one (a
  particle coming near, a neighbour removed),
- the walls change (`Engine.run` compares them with the walls of the last run) or `Engine.wake_all`
  is called (after editing positions or velocities from outside).

Mass, radius, external force and walls change only between runs (the coupling sets them), so `Engine.run`
checks them once at its start (`integrate.wake_changed`); the contacts and the list are watched every step.

Waking starts the particle from rest at its frozen position, where the springs hold the energy they held
when it fell asleep: freezing and waking create no energy (a frozen body does no work on the bodies
that touch it).

The idea is the deactivation of rigid-body engines (Bullet's islands and deactivation time, Chrono's
sleeping bodies), with the thresholds stated as speeds and accelerations of each particle.
"""

from __future__ import annotations

from dataclasses import dataclass

from cdmelt.toolkit.errors import ConfigError

from .kernel_data import SleepSettings


@dataclass(frozen=True)
class Sleeping:
    """Thresholds of the sleeping mode (see the module docstring); defaults for the packed beds of the thesis
    (parcels of 11-28 mm, DEM step 1e-4 s): in the settled wax-layer bed the two-step mean acceleration of
    99 % of the parcels is below 0.3 m/s2 and their speed below 4e-4 m/s."""

    speed_m_s: float = 1e-3             #: speed below which a particle may fall asleep [m/s]
    acceleration_m_s2: float = 0.5      #: two-step mean net acceleration below which it may fall asleep [m/s2]
    force_change_m_s2: float = 0.5      #: change of the two-step mean force per step over mass [m/s2]
    steps: int = 100                    #: consecutive steps below all three before it falls asleep [-]
    wake_acceleration_m_s2: float = 1.0  #: change of a contact's normal force or the external force over
    #: the sleeper's mass that wakes it [m/s2]

    def __post_init__(self):
        for name in ("speed_m_s", "acceleration_m_s2", "force_change_m_s2", "wake_acceleration_m_s2"):
            value = getattr(self, name)
            if not value > 0:
                raise ConfigError(f"sleeping {name} = {value!r} is outside the allowed range (0, inf)")
        if int(self.steps) != self.steps or self.steps < 1:
            raise ConfigError(f"sleeping steps = {self.steps!r} is outside the allowed range [1, inf) (integer)")

    def settings(self) -> SleepSettings:
        """The kernels' constants of this mode, switched on."""
        return SleepSettings(True, float(self.speed_m_s), float(self.acceleration_m_s2),
                             float(self.force_change_m_s2), int(self.steps), float(self.wake_acceleration_m_s2))


#: The kernels' constants with the mode off.
SLEEP_OFF = SleepSettings(False, 0.0, 0.0, 0.0, 0, 0.0)


def sleeping_from_scene(scene):
    """`Sleeping` of a scene's [dem] keys (``sleep = true`` and the ``sleep_*`` thresholds), None when off."""
    dem = scene.dem
    if dem is None or not dem.sleep:
        return None
    return Sleeping(dem.sleep_speed_m_s, dem.sleep_acceleration_m_s2, dem.sleep_force_change_m_s2, dem.sleep_steps,
                    dem.wake_acceleration_m_s2)
