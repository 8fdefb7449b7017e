"""Size limits checked before work starts: what a request would cost in memory and time, and the limits it must fit.

A size a user gives (a run's duration, a playback's frames per second, a campaign's runs, a chain's links, a
singularity map's grid) is turned into an :class:`Estimate` (bytes of memory, seconds of computation) by the
formulas below, before any array is allocated; :meth:`SizeLimits.check` refuses it with a
:class:`~underactuated_os.exceptions.ResourceLimitError` (naming the field, the value, the estimate, the limit and how
to lift it) when it exceeds ``max_memory_gb`` or ``max_seconds``.

The constants were measured on this package (Python 3.11, Pinocchio 3, a 2-core x86-64 machine) and are rounded so
that the time estimates are on the low side (a faster machine should not see a request refused that it could run)
and the memory estimates on the high side of what was measured. They are estimates, for refusing what is orders of
magnitude too large, not predictions to the percent.

Every checked function takes ``limits=`` (a :class:`SizeLimits`; None: :data:`DEFAULT_LIMITS`); :data:`UNLIMITED`
lifts both limits, as ``--allow-large`` does on the command line.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .exceptions import ResourceLimitError, SizeError

__all__ = [
    "DEFAULT_LIMITS",
    "UNLIMITED",
    "Estimate",
    "SizeLimits",
    "campaign_estimate",
    "chain_estimate",
    "data_bytes",
    "frames_estimate",
    "grid_estimate",
    "log_row_bytes",
    "resolve_limits",
    "simulation_estimate",
]

DEFAULT_MAX_MEMORY_GB = 2.0
"""Memory a single request may need by default [GB] (1 GB = 1e9 bytes)."""
DEFAULT_MAX_SECONDS = 24 * 3600.0
"""Computation a single request may need by default [s]: a day, so only what would run for days is refused."""

# ---------------------------------------------------------------------------------------------- measured constants
MODE_BYTES = 64
"""Bytes of a log row's ``mode`` (numpy ``<U16``: 16 characters of 4 bytes)."""
SUBSTEP_S = 5e-6
"""Time of one RK4 substep of a 2-joint arm [s] (10 us measured)."""
PERIOD_S = 25e-6
"""Time of one control step of a 2-joint arm (the supervisor, the controller's fast path, the log) [s] (50 us
measured; 85 us a period with 4 substeps, 120 us for a 3-joint arm)."""
DATA_BYTES_PER_DOF3 = 36.0
"""Pinocchio ``Data`` of an n-joint chain holds four n x n x n tensors (second-order derivatives): 34.5 n^3 bytes
measured (275 MB at n = 200); rounded up."""
DATA_BYTES_PER_DOF2 = 1000.0
"""... plus its n x n matrices, which dominate below some 50 joints (6.4 MB measured at n = 50, 39 MB at 100)."""
DATA_SECONDS_PER_DOF3 = 6e-8
"""``model.createData()`` of an n-joint chain: 0.63 s measured at n = 200 (7.8e-8 n^3 s); rounded down."""
FRAME_NODE_BYTES = 128
"""A display frame's placement of one scene node (a 4 x 4 float64 matrix)."""
HTML_FRAME_NODE_BYTES = 1000
"""Peak memory of one node's keyframe in the HTML export (Python lists, msgpack, base64 and the page's text), on the
high side of the 0.7 kB measured (arai2dof, 9000 frames: 63 MB more than 900 frames)."""
HTML_FRAME_NODE_S = 20e-6
"""Time to record one node's keyframe in the HTML export [s] (50 us measured)."""
GRID_POINT_S = 300e-6
"""Time of one dynamics evaluation of a singularity map (the terms and the Jacobian at a grid point) [s] (1 ms
measured point by point on a 2-joint arm)."""
GRID_BATCH_S = 2e-6
"""Time per grid point of the batched measure [s] (3-4.5 us measured on a 2-joint arm)."""
CAMPAIGN_RUN_BYTES = 3200
"""Memory a campaign holds per run: its plan entry (180 B), its record (2 kB), its place in the result indexes and
its line of records.jsonl (measured)."""


@dataclass(frozen=True)
class Estimate:
    """What a request would cost.

    Attributes:
        memory_bytes: memory it allocates [bytes].
        seconds: computation it takes [s] (a low estimate).
        detail: how the estimate was made, for the error message.
    """

    memory_bytes: float
    seconds: float
    detail: str = ""

    @property
    def memory_gb(self) -> float:
        """The memory [GB]."""
        return self.memory_bytes / 1e9


@dataclass(frozen=True)
class SizeLimits:
    """The most memory and time a single request may need; None lifts a limit.

    Attributes:
        max_memory_gb: memory [GB] (default 2).
        max_seconds: computation [s] (default a day).
    """

    max_memory_gb: float | None = DEFAULT_MAX_MEMORY_GB
    max_seconds: float | None = DEFAULT_MAX_SECONDS

    def __post_init__(self):
        for name in ("max_memory_gb", "max_seconds"):
            x = getattr(self, name)
            if x is None:
                continue
            if isinstance(x, bool) or not isinstance(x, int | float) or not (math.isfinite(x) and x > 0):
                raise SizeError(f"SizeLimits.{name} = {x!r}: give a positive finite number, or None for no limit")

    def check(self, field: str, value, estimate: Estimate, *, override: str) -> Estimate:
        """Return ``estimate`` when it fits, else raise.

        Args:
            field: the argument's name, as the user wrote it (``"duration"``, ``"--n"``).
            value: its value.
            estimate: what it would cost.
            override: how to lift the limit (an argument or a flag), for the message.

        Raises:
            ResourceLimitError: the estimate exceeds a limit.
        """
        exceeded = None
        if self.max_memory_gb is not None and estimate.memory_bytes > self.max_memory_gb * 1e9:
            exceeded = f"max_memory_gb = {self.max_memory_gb:g}"
        elif self.max_seconds is not None and estimate.seconds > self.max_seconds:
            exceeded = f"max_seconds = {self.max_seconds:g}"
        if exceeded is not None:
            raise ResourceLimitError(field, value, memory_bytes=estimate.memory_bytes, seconds=estimate.seconds,
                                     limit=exceeded, override=override, detail=estimate.detail)
        return estimate


DEFAULT_LIMITS = SizeLimits()
"""The limits a request gets when it names none: 2 GB and a day."""
UNLIMITED = SizeLimits(None, None)
"""No limit (what ``--allow-large`` passes)."""


def resolve_limits(limits: SizeLimits | None) -> SizeLimits:
    """``limits``, or :data:`DEFAULT_LIMITS` for None.

    Raises:
        SizeError: ``limits`` is neither None nor a :class:`SizeLimits`.
    """
    if limits is None:
        return DEFAULT_LIMITS
    if not isinstance(limits, SizeLimits):
        raise SizeError(f"limits = {limits!r}: give a SizeLimits (e.g. SizeLimits(max_memory_gb=8)), UNLIMITED, or "
                        "None for the defaults")
    return limits


# ---------------------------------------------------------------------------------------------- the estimates
def log_row_bytes(nq: int, nv: int, n_active: int, n_components: int) -> int:
    """Bytes of one row of a :class:`~underactuated_os.simulation.log.SimulationLog`.

    t, q (nq), v (nv), tau, x_des, xd_des, error (n_active each), p (n_components) and measure in float64, the brake
    flag and the mode string.
    """
    return 8 * (2 + nq + nv + 4 * n_active + n_components) + 1 + MODE_BYTES


def _period_seconds(nv: int, substeps: int) -> float:
    return (PERIOD_S + SUBSTEP_S * substeps) * max(1.0, nv / 2.0)


def simulation_estimate(periods: int, substeps: int, nq: int, nv: int, n_active: int, n_components: int) -> Estimate:
    """A run of ``periods`` control periods: its log (allocated whole at the start) and its loop."""
    rows = periods + 1
    row = log_row_bytes(nq, nv, n_active, n_components)
    return Estimate(float(rows) * row, periods * _period_seconds(nv, substeps),
                    f"{rows:.6g} log rows of {row} bytes")


def chain_estimate(n: int) -> Estimate:
    """Loading an n-link chain: two Pinocchio ``Data`` (the robot's and the first controller's or copy's)."""
    each = data_bytes(n)
    return Estimate(2 * each, 2 * DATA_SECONDS_PER_DOF3 * float(n) ** 3,
                    f"Pinocchio's data grows as n^3: about {each / 1e9:.2g} GB each")


def data_bytes(n: int) -> float:
    """Memory of one Pinocchio ``Data`` of an n-joint chain [bytes] (high side)."""
    return DATA_BYTES_PER_DOF3 * float(n) ** 3 + DATA_BYTES_PER_DOF2 * float(n) ** 2


def frames_estimate(duration_s: float, fps: float, nodes: int, *, html: bool, rate: float = 1.0) -> Estimate:
    """A playback of ``duration_s`` simulated seconds at ``fps`` frames per simulated second, ``nodes`` scene nodes.

    ``html``: the self-contained export (every frame becomes keyframes in the page); else the live playback, whose
    time is the wall clock's ``duration_s / rate``.
    """
    frames = math.floor(max(0.0, duration_s) * fps) + 2.0
    poses = frames * nodes * FRAME_NODE_BYTES
    if html:
        return Estimate(poses + frames * nodes * HTML_FRAME_NODE_BYTES, frames * nodes * HTML_FRAME_NODE_S,
                        f"{frames:.6g} frames of {nodes} scene nodes")
    return Estimate(poses, max(0.0, duration_s) / rate, f"{frames:.6g} frames of {nodes} scene nodes, played at "
                                                         f"{rate:g} x real time")


def grid_estimate(points: int, nv: int, rows: int, n_passive: int, *, evaluations: int) -> Estimate:
    """A singularity map of ``points`` grid points, with ``evaluations`` dynamics evaluations.

    The batched measure holds, per point, the Jacobian rows and the passive rows of M, their concatenation and
    their decomposition (five copies in all: 184 B a point for a 2-joint arm, 159 B measured); ``evaluations`` is
    ``points`` point by point, fewer when the first joint's rotation is factored out.
    """
    per_point = 8 * (5 * (rows + n_passive) * nv + 2 + rows)
    return Estimate(float(points) * per_point,
                    evaluations * GRID_POINT_S * max(1.0, nv / 2.0) + points * GRID_BATCH_S,
                    f"{points:.6g} grid points")


def campaign_estimate(runs: int, run_seconds: float, workers: int, log_bytes: float) -> Estimate:
    """A campaign of ``runs`` runs of ``run_seconds`` each on ``workers`` workers, each holding one log of
    ``log_bytes``.
    """
    w = max(1, int(workers))
    return Estimate(float(runs) * CAMPAIGN_RUN_BYTES + w * log_bytes, runs * run_seconds / w,
                    f"{runs:.6g} runs of about {run_seconds:.3g} s on {w} worker(s)")
