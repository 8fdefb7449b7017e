"""Batched simulation: N plants that differ in their parameters, references, sensor draws and initial states,
stepped together in numpy, each plant's log equal to its own ``simulate``.

The modules, lowest first: :mod:`.dynamics` (RNEA, CRBA, frame Jacobians and Jdot v of N serial arms, vectorized
over the plants), :mod:`.law` (the controller's law on the nominal model at N measured states), :mod:`.sensing`
(the sensors' draws), :mod:`.logs` (the plants' logs) and :mod:`.simulate` (:func:`simulate_batch` and its
:class:`BatchResult`). With ``jit=True`` (numba, the ``batch-jit`` extra) the whole run is compiled: :mod:`.compiled`
(the arm's tapes as generated functions, the inputs and logs around) calls :mod:`.kernel_loop` (the loop, compiled
once per machine) and :mod:`.kernel_linalg` (its small dense linear algebra).
"""

from __future__ import annotations

from ..exceptions import BatchUnsupported
from .dynamics import BatchDynamics
from .law import BatchLaw
from .simulate import BatchResult, simulate_batch

__all__ = ["BatchDynamics", "BatchLaw", "BatchResult", "BatchUnsupported", "simulate_batch"]
