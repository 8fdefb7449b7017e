r"""Optional compiled backend: the control law and the plant's dynamics generated to C with CasADi.

The robot's dynamics are rebuilt symbolically from its Pinocchio model by the recursive Newton-Euler algorithm
(:mod:`.symbolic`); operational coordinates (Cartesian components of a frame and joint angles) and their Jacobian
and :math:`\dot J\dot q` follow by automatic differentiation, the control law is the square system of
:class:`~underactuated_os.controllers.OperationalSpaceController` (:mod:`underactuated_os.controllers.law`), and
the plant's zero-order-hold period is four classical RK4 substeps, as in
:func:`~underactuated_os.simulation.simulate`. CasADi writes C; gcc compiles it with a small driver
(:mod:`.templates`) that loops over a whole run (:mod:`.build` generates, compiles and caches); ``ctypes`` calls it
once per run (or once per control step).

Two entry points: :func:`compile_loop` (law and plant: a whole run in one C call, :mod:`.loop`) and
:func:`compile_plant` (the plant's control period only, which ``simulate(..., engine="compiled")`` calls
from the Python loop, so brakes, launches, sensors and singularity policies all still apply, :mod:`.plant`).

Scope: revolute and prismatic joints (no continuous joints); for :func:`compile_loop`, Cartesian and joint
coordinates (and stacks of them), no brakes, sensors or singularity policies (the compiled loop reports the
singularity measure but does not stop). Requires ``pip install casadi`` and a C compiler (``cc``/``gcc``).

Modules: :mod:`.symbolic` (symbolic dynamics, coordinates, the law and the plant period), :mod:`.templates` (the C
drivers and the CPython extension), :mod:`.build` (code generation, compiler, cache), :mod:`.plant`
(:func:`compile_plant`), :mod:`.loop` (:func:`compile_loop`).
"""

from ...exceptions import CompiledBackendError
from .loop import CompiledLoop, compile_loop
from .plant import CompiledPlant, compile_plant
from .symbolic import symbolic_terms

__all__ = ["CompiledBackendError", "CompiledLoop", "CompiledPlant", "compile_loop", "compile_plant", "symbolic_terms"]
