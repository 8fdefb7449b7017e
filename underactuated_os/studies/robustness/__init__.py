r"""Robustness campaigns: a scenario run many times on perturbed plants while the controller keeps the nominal model.

A campaign takes a nominal :class:`~underactuated_os.model.robot.Robot` (the controller's model), a :class:`Scenario`
(the paper's Fig. 6(a) step, Fig. 7(a) ramp or Fig. 10(a) line tracking on arai2dof; on any other arm the tip
step of ``uos simulate``, :class:`TipStepScenario`) and a list of :class:`Perturbation`\ s,
one axis and one size each. Every perturbation is run ``n`` times (once when its axis has no randomness) on a plant
that differs from the model along that axis only, and every run is recorded: success (target reached within the
scenario's tolerance, no singularity or simulation error), the final and largest errors, the deviation of the active
error from the nominal run's (the error the model mismatch causes), the passive components' deviation, and the
peak torque. :meth:`CampaignResult.scores` gives the success rate of each axis at each size and
:meth:`CampaignResult.plot` draws success against size, one curve per axis.

Perturbation axes (:data:`AXES`):

========================  ==============  =============================================================
axis                      size            the plant differs from the model by
========================  ==============  =============================================================
``mass``                  fraction        each body's mass and rotational inertia x (1 + d), d ~ U(-f, f)
``inertia``               fraction        each body's rotational inertia about its centre of mass x (1 + d)
``com``                   fraction        each body's centre of mass (its lever from the joint) x (1 + d)
``armature``              fraction        each joint's rotor inertia x (1 + d)
``friction``              fraction        each joint's viscous friction x (1 + d)
``passive_friction``      N m s/rad       viscous friction added on the passive joints (nominally 0)
``payload``               kg              a point mass at the tip the model does not know
``quantization``          counts/rev      encoders on every joint (velocity by backward difference)
``position_noise``        rad             Gaussian noise on the measured positions (std)
``velocity_noise``        rad/s           Gaussian noise on the measured velocities (std)
``torque_limit``          N m             the motors saturate at +/- this torque
``delay``                 samples         the torque applied is the one computed k control periods earlier
``measurement_delay``     samples         the controller sees the state measured k control periods earlier
``torque_noise``          N m             Gaussian noise on every motor's torque (std, a draw per period)
``torque_lag``            s               every motor's torque follows its command with this time constant
``torque_steps``          N m             random +-size torque steps on every motor, every 0.25 s
``torque_band_noise``     N m             5 Hz band-limited noise on every motor's torque (std)
``active_coulomb``        N m             Coulomb friction (breakaway at the same level) on the active joints
``passive_coulomb``       N m             Coulomb friction (breakaway at the same level) on the passive joints
``active_static``         N m             breakaway friction on the active joints (sliding at half of it)
``passive_static``        N m             breakaway friction on the passive joints (sliding at half of it)
========================  ==============  =============================================================

The sensor, motor and delay axes run through :class:`~underactuated_os.simulation.hardware.Hardware`
(:mod:`.hardware_axes`); the dry-friction axes through the plant's
:class:`~underactuated_os.model.DryFriction` (:mod:`.friction_axes`), stuck and slipped exactly by the simulator.

Each run's random numbers come from ``numpy.random.SeedSequence(seed, spawn_key=(stream,))`` where the stream is
a function of the run's index in the campaign's plan (never of the worker), so a campaign gives the same records
whatever executes it. By default (``common_random_numbers=True``) the stream is the run's replicate index: the same
replicate draws the same numbers d in [-1, 1] for every axis and size (the factors of the 30 % run are those of the
10 % run scaled by three), which makes the success-against-size curves smooth for a given n and the comparisons
between sizes paired. With ``common_random_numbers=False`` the stream is the run index itself: every run draws
independent numbers.

Execution: the runs are grouped in chunks, each chunk is one task of a :class:`concurrent.futures.Executor`
(default: a :class:`~concurrent.futures.ProcessPoolExecutor` whose workers die with their parent, SIGKILL included,
:func:`process_pool`; :class:`SerialExecutor` runs in the calling process; ``distributed.Client(address)
.get_executor()`` runs on a Dask cluster). With ``results_path`` every finished chunk is written as one JSON file,
atomically, as soon as it arrives; a campaign started again on the same directory (after a crash or a kill) reads
them and runs only the missing runs, so every run ends up exactly once. Before anything is planned, the campaign's
size (its runs' records and time, :func:`campaign_size`) is checked against ``limits``.

The sub-package's modules, lowest first: :mod:`.axes` (axes and perturbations), :mod:`.friction_axes` (the dry-
friction axes), :mod:`.plants` (perturbed plants), :mod:`.delay` (the delayed loop), :mod:`.hardware_axes` (the
runs' hardware), :mod:`.scenarios` (the experiments and their metrics), :mod:`.runner` (one run, the plan, chunks
and executors), :mod:`.workers` (worker processes that die with their parent), :mod:`.store` (the resumable results
directory), :mod:`.report` (Markdown and figure) and :mod:`.results` (the campaign and its result). The command line
is ``uos robustness`` (:mod:`underactuated_os.cli.robustness`).
"""

from __future__ import annotations

from ...exceptions import CampaignError, CampaignMismatch, PerturbationError
from .axes import AXES, CONTROLLERS, DEFAULT_SIZES, Axis, Perturbation, default_perturbations
from .delay import DelayedSupervisor
from .friction_axes import FRICTION_AXES, plant_friction
from .hardware_axes import HARDWARE_AXES, run_hardware
from .plants import PLANT_AXES, copy_robot, perturbed_robot
from .report import format_number, plot_scores, scores_markdown
from .results import CampaignResult, campaign_size, robustness_campaign
from .runner import RunSpec, SerialExecutor, execute_run, plan_runs, run_generator, run_scenario
from .scenarios import (
    SCENARIOS,
    Nominal,
    PathScenario,
    RampScenario,
    Scenario,
    StepScenario,
    TipStepScenario,
    default_scenario,
    get_scenario,
)
from .store import FORMAT_VERSION
from .workers import die_with_parent, process_pool

__all__ = [
    "AXES",
    "CONTROLLERS",
    "DEFAULT_SIZES",
    "FORMAT_VERSION",
    "FRICTION_AXES",
    "HARDWARE_AXES",
    "PLANT_AXES",
    "SCENARIOS",
    "Axis",
    "CampaignError",
    "CampaignMismatch",
    "CampaignResult",
    "DelayedSupervisor",
    "Nominal",
    "PathScenario",
    "Perturbation",
    "PerturbationError",
    "RampScenario",
    "RunSpec",
    "Scenario",
    "SerialExecutor",
    "StepScenario",
    "TipStepScenario",
    "campaign_size",
    "copy_robot",
    "default_perturbations",
    "default_scenario",
    "die_with_parent",
    "execute_run",
    "format_number",
    "get_scenario",
    "perturbed_robot",
    "plan_runs",
    "plant_friction",
    "plot_scores",
    "process_pool",
    "robustness_campaign",
    "run_generator",
    "run_hardware",
    "run_scenario",
    "scores_markdown",
]
