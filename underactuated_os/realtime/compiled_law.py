"""The compiled law in the control loop: a tracking supervisor whose operational command is the controller's
compiled fast path (:func:`underactuated_os.engines.compiled.compile_loop`, through its CPython extension).

The command is the same law as :meth:`~underactuated_os.controllers.OperationalSpaceController.command` (tested
there to round-off); the singularity check is the controller's (the measure below its threshold raises
:class:`~underactuated_os.exceptions.DynamicSingularityError`). Scope: the compiled loop's (Cartesian and joint
coordinates), the ``"raise"`` policy, no braked launch: other supervisors run the Python law.
"""

from __future__ import annotations

import numpy as np

from ..controllers.supervisor import StepOutput, TrackingSupervisor
from ..exceptions import DynamicSingularityError, InvalidArgument

__all__ = ["CompiledTracking"]


class CompiledTracking:
    """A :class:`~underactuated_os.controllers.supervisor.TrackingSupervisor` run by the compiled law.

    Raises:
        InvalidArgument: a supervisor the compiled law does not cover (another policy, a launch, not a tracker).
        CompiledBackendError: no C compiler, or coordinates the compiled law does not cover.
    """

    def __init__(self, sup):
        if not isinstance(sup, TrackingSupervisor) or sup.launch is not None or sup.policy != "raise":
            raise InvalidArgument("law", "compiled", "the compiled law runs an operational-space controller with "
                                  "the 'raise' policy and no braked launch",
                                  "Use law='python' for this supervisor.")
        from ..engines.compiled import compile_loop

        self.sup = sup
        self.controller = sup.controller
        self.robot, self.coords, self.active = sup.robot, sup.coords, sup.active
        self.reference = sup.reference
        self.compiled = compile_loop(self.controller, control_dt=self.controller.dt)
        r = self.robot.n_active
        self._tau = np.zeros(r)
        self._q = np.zeros(self.robot.nv)
        self._v = np.zeros(self.robot.nv)
        self._ref = [np.zeros(r) for _ in range(3)]

    def controllers(self) -> list:
        return [self.controller]

    def set_control_dt(self, dt: float) -> None:
        self.controller.dt = float(dt)

    def reset(self) -> None:
        self.sup.reset()

    def step(self, t, q, v, brake_engaged):
        x, xd, xdd = self._ref
        for buf, val in zip(self._ref, self.reference(t), strict=True):
            buf[:] = np.asarray(val, dtype=float).reshape(-1)
        rows = self.controller.active_rows
        if brake_engaged:
            p = self.coords.evaluate(q, v).value
            return StepOutput(np.zeros_like(self._tau), "braked", p, x.copy(), xd.copy(), x - p[rows])
        self._q[:] = q
        self._v[:] = v
        measure = self.compiled.step_into(self._q, self._v, x, xd, xdd, self._tau)
        threshold = self.controller.singularity_threshold
        if measure < threshold or measure == 0.0:
            raise DynamicSingularityError(q, v, measure, threshold, t)
        p = self.coords.evaluate(q, v).value
        return StepOutput(self._tau.copy(), "operational", p, x.copy(), xd.copy(), x - p[rows], measure)
