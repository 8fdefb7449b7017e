"""The checks of a run's arguments: the settings of :func:`~.simulator.simulate`, its brakes and its sensors.

:func:`check_run` is what :func:`~.simulator.prepare_run` calls first (every engine's run goes through it);
:func:`check_brakes` and :func:`check_sensor` run when a :class:`~.simulator.Brakes` or a
:class:`~.sensors.Sensor` is built. Each raises :class:`~underactuated_os.exceptions.InvalidArgument` naming the
field, its value and the fix, so that no setting is applied silently (a torque limit of -1 N m, a brake release at
NaN that never comes, a duration that is not a whole number of control periods).
"""

from __future__ import annotations

import numpy as np

from ..checks import check_choice, check_int, check_number, check_optional_number, check_vector
from ..exceptions import InvalidArgumentType
from .run_size import run_periods

__all__ = ["check_brakes", "check_run", "check_sensor"]

def check_run(duration, control_dt, substeps, torque_limit, n_active: int, policy: str, policies
              ) -> tuple[float, float, int | None, np.ndarray | None, int]:
    """Check a run's settings.

    Args:
        duration: simulated time [s]: finite, >= 0 and a whole number of control periods.
        control_dt: control period [s]: finite, > 0 and at most ``duration`` (unless the duration is 0).
        substeps: integration steps per period: an integer >= 1, or None (chosen from the plant's stiffness).
        torque_limit: None, or a symmetric limit per active torque [N m]: > 0 (inf: none), a number or shape (r,).
        n_active: the number of motors r.
        policy: the singularity policy, one of ``policies``.

    Returns:
        (duration, control_dt, substeps, the limit as an array of shape (r,) or None, the number of periods).
    """
    control_dt = check_number("control_dt", control_dt, low=0.0, low_open=True, unit="s",
                              fix="Pass the control period in seconds, e.g. control_dt=0.002.")
    duration = check_number("duration", duration, low=0.0, unit="s", fix="Pass the simulated time in seconds.")
    if substeps is not None:  # None: chosen from the plant's stiffness (simulation/stiffness.py)
        substeps = check_int("substeps", substeps, low=1,
                             fix="Pass the integration steps per control period, e.g. 4, or None for the automatic "
                                 "choice.")
    n = run_periods(duration, control_dt)  # DurationMismatch (an InvalidArgument) unless whole periods
    check_choice("policy", policy, policies, "Pass policy='raise', 'brake' or 'switch'.")
    limit = None
    if torque_limit is not None:
        limit = check_vector("torque_limit", torque_limit, (n_active,), low=0.0, low_open=True, unit="N m",
                             allow_inf=True, broadcast=True,
                             fix="Pass a positive limit per motor (a number or one per active joint; inf for none), "
                                 "or None for the URDF's effort limits.")
    return duration, control_dt, substeps, limit, n


def check_brakes(brakes) -> None:
    """A :class:`~.simulator.Brakes`: ``engaged`` a bool, the command times None or finite >= 0 [s], the delays
    finite >= 0 [s].
    """
    if not isinstance(brakes.engaged, bool | np.bool_):
        raise InvalidArgumentType("Brakes.engaged", brakes.engaged, "it must be True or False")
    for name in ("release_at", "engage_at"):
        check_optional_number(f"Brakes.{name}", getattr(brakes, name), low=0.0, unit="s",
                              fix=f"Pass the time of the {name.split('_')[0]} command in seconds, or None for never.")
    for name in ("release_delay", "engage_delay"):
        check_number(f"Brakes.{name}", getattr(brakes, name), low=0.0, unit="s",
                     fix="Pass the actuation delay in seconds (0 for none).")


def check_sensor(sensor) -> None:
    """A :class:`~.sensors.Sensor`: counts per revolution None or an integer >= 1, noise levels finite >= 0, the seed
    an integer >= 0.
    """
    if sensor.counts_per_rev is not None:
        check_int("Sensor.counts_per_rev", sensor.counts_per_rev, low=1,
                  fix="Pass the encoder's counts per revolution (>= 1), or None for exact positions.")
    for name in ("position_noise_std", "velocity_noise_std"):
        check_number(f"Sensor.{name}", getattr(sensor, name), low=0.0, unit="rad or m" if "position" in name else
                     "rad/s or m/s", fix="Pass a standard deviation >= 0 (0 for no noise).")
    check_int("Sensor.seed", sensor.seed, low=0, fix="Pass an integer seed >= 0.")
