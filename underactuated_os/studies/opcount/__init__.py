r"""Operation counts of the torque computation against the paper's count for eq. (11).

The paper (Arai, Tanie & Tachi 1993) states that eq. (11) takes

.. math::

    P(n, r) = n^3 - 2n^2 r + n r^2 + 7n^2 - 3nr + 2r^2 = n m^2 + 7n^2 - 3nr + 2r^2, \qquad m = n - r,

multiplications *plus* the inversion of the m x m matrix :math:`M_p H_p`, taking :math:`H = J^{-1}` as given.
For r = n - 1, P = 6n^2 + 2. This package counts what our algorithms really do, on the same inputs the torque
needs (M, b, :math:`J_x`, :math:`(\dot J v)_x`, :math:`\ddot x`; no :math:`J^{-1}`, which our algorithms never
form), and compares.

Modules: :mod:`.counting` (the counted scalars :class:`Counted`, what is counted), :mod:`.algorithms` (the
instrumented algorithms, the derivation of their counts: the controller's square system and the cheaper
passive-first :func:`fast_torque`; the Gauss-Jordan inversion), :mod:`.formulas` (closed forms, the paper's count),
:mod:`.report` (the comparison table, its Markdown and a plot). The command line is ``uos opcount``
(:mod:`underactuated_os.cli.opcount`).
"""

from .algorithms import (
    back_substituted,
    counted_gauss_jordan_inverse,
    fast_torque,
    instrumented_fast_torque,
    instrumented_square_system_torque,
)
from .counting import Counted, OpCount, OpCounter
from .formulas import (
    fast_count,
    our_multiplications,
    paper_inversion_multiplications,
    paper_multiplications,
    square_system_count,
)
from .report import CountRow, format_table, markdown_document, plot_counts, table

__all__ = [
    "CountRow",
    "Counted",
    "OpCount",
    "OpCounter",
    "back_substituted",
    "counted_gauss_jordan_inverse",
    "fast_count",
    "fast_torque",
    "format_table",
    "instrumented_fast_torque",
    "instrumented_square_system_torque",
    "markdown_document",
    "our_multiplications",
    "paper_inversion_multiplications",
    "paper_multiplications",
    "plot_counts",
    "square_system_count",
    "table",
]
