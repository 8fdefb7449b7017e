r"""Optional compiled backend: the control law and the plant's dynamics in C, one kernel with loops over joints.

The kernel (:mod:`.kernel`) is the same C for every robot: kinematics, the recursive Newton-Euler algorithm for
:math:`b(q, \dot q)`, the composite-rigid-body algorithm for M (armature included), a Cholesky solve for the plant's
accelerations and an LU solve for the law's square system, the Jacobian and :math:`\dot J\dot q` of frame points.
The robot enters as data (:mod:`.model_data`: joint placements, axes, inertias, friction, gravity; the
controller's components, active rows and gains), so the generated source grows linearly with the number of joints
and compiles in about a second at any size. The law is the square system of
:class:`~underactuated_os.controllers.OperationalSpaceController` (:mod:`underactuated_os.controllers.law`), term
for term; the plant's zero-order-hold period is four classical RK4 substeps, as in
:func:`~underactuated_os.simulation.simulate` (:mod:`.templates`). :mod:`.build` compiles and caches; ``ctypes``
(or a CPython extension, for the law's step) calls it once per run or once per control step.

Two entry points: :func:`compile_loop` (law and plant: a whole run in one C call, :mod:`.loop`) and
:func:`compile_plant` (the plant's control period only, which ``simulate(..., engine="compiled")`` calls
from the Python loop, so brakes, launches, sensors and singularity policies all still apply, :mod:`.plant`).

Scope: revolute and prismatic joints (no continuous joints); for :func:`compile_loop`, Cartesian and joint
coordinates (and stacks of them), no brakes, sensors or singularity policies (the compiled loop reports the
singularity measure but does not stop). Requires a C compiler (``cc``/``gcc``); :func:`symbolic_terms` (the
dynamics rebuilt in CasADi, an independent check, :mod:`.symbolic`) needs ``pip install casadi``.
"""

from ...exceptions import CompiledBackendError
from .loop import CompiledLoop, compile_loop
from .plant import CompiledPlant, compile_plant
from .symbolic import symbolic_terms

__all__ = ["CompiledBackendError", "CompiledLoop", "CompiledPlant", "compile_loop", "compile_plant", "symbolic_terms"]
