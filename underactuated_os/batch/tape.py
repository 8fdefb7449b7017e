"""A recorded sequence of scalar operations (a tape), evaluated on arrays of N plants in one numpy call per operation.

Code written for scalars (``+``, ``-``, ``*``, ``/``, :func:`sin`, :func:`cos`, :func:`sqrt`) runs once on
:class:`Sym` values; every operation whose operands are all numbers is computed at once (constant folding: the zeros
and ones of joint axes and placements vanish), identical operations are recorded once (common subexpressions), and
what remains is a list of ufunc calls. Evaluating the tape on arrays of shape (N,) costs one numpy call per
operation whatever N, so its cost per plant falls with N until memory bandwidth sets it.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Sequence

import numpy as np

__all__ = ["Sym", "Tape", "cos", "sin", "sqrt"]

_UFUNCS = {"add": np.add, "sub": np.subtract, "mul": np.multiply, "div": np.divide, "neg": np.negative,
           "sin": np.sin, "cos": np.cos, "sqrt": np.sqrt}
_SCALAR = {"add": lambda a, b: a + b, "sub": lambda a, b: a - b, "mul": lambda a, b: a * b,
           "div": lambda a, b: a / b, "neg": lambda a: -a, "sin": math.sin, "cos": math.cos, "sqrt": math.sqrt}


class Tape:
    """The operations recorded so far: inputs first, then ``(ufunc, operand registers or numbers)``."""

    def __init__(self):
        self.n_inputs = 0
        self.ops: list[tuple[str, tuple]] = []
        self._seen: dict[tuple, Sym] = {}

    def input(self) -> Sym:
        """A new input (its register is its order among the inputs)."""
        if self.ops:
            raise RuntimeError("inputs come before the operations")
        self.n_inputs += 1
        return Sym(self, self.n_inputs - 1)

    def inputs(self, n: int) -> list[Sym]:
        return [self.input() for _ in range(n)]

    def record(self, op: str, args: tuple):
        if all(not isinstance(a, Sym) for a in args):
            return _SCALAR[op](*args)
        key = (op, tuple(a.i if isinstance(a, Sym) else ("c", a) for a in args))
        hit = self._seen.get(key)
        if hit is None:
            hit = Sym(self, self.n_inputs + len(self.ops))
            self.ops.append((op, key[1]))
            self._seen[key] = hit
        return hit

    def _program(self, outputs: Sequence) -> tuple[list, list]:
        """The operations the outputs need, in order, and the outputs as (is a register, register or number)."""
        need = {o.i for o in outputs if isinstance(o, Sym)}
        keep = []
        for k in range(len(self.ops) - 1, -1, -1):
            reg = self.n_inputs + k
            if reg in need:
                op, args = self.ops[k]
                keep.append((reg, _UFUNCS[op], args))
                need.update(a for a in args if not isinstance(a, tuple))
        keep.reverse()
        return keep, [(True, o.i) if isinstance(o, Sym) else (False, float(o)) for o in outputs]

    def scalar_source(self, name: str, outputs: Sequence, groups: Sequence[int],
                      trig: tuple[int, int] | None = None) -> str:
        """The tape as the Python source of one scalar function of one plant: ``name(*arrays, out)``, the inputs in
        ``groups`` consecutive arrays of those lengths (in input order), the outputs written to ``out``; only the
        operations the outputs need, in straight-line code (``math`` for the functions).

        ``trig = (n, offset)``: the sine and cosine of the first n inputs are not computed but read from the first
        array, ``x0[offset + j]`` and ``x0[offset + n + j]`` (the caller supplies them, e.g. by angle addition).
        """
        keep, outs = self._program(outputs)
        n_trig, at = (0, 0) if trig is None else trig
        names = [f"x{g}" for g in range(len(groups))]
        lines = [f"def {name}({', '.join(names)}, out):"]
        i = 0
        for g, width in enumerate(groups):
            lines += [f"    r{i + c} = x{g}[{c}]" for c in range(width)]
            i += width
        for reg, f, args in keep:
            if f in (np.sin, np.cos) and not isinstance(args[0], tuple) and args[0] < n_trig:
                lines.append(f"    r{reg} = x0[{at + args[0] + (n_trig if f is np.cos else 0)}]")
                continue
            text = [repr(float(a[1])) if isinstance(a, tuple) else f"r{a}" for a in args]
            lines.append(f"    r{reg} = " + _JIT_OPS[f.__name__].format(*text))
        lines += [f"    out[{j}] = " + (f"r{x}" if is_sym else repr(float(x))) for j, (is_sym, x) in enumerate(outs)]
        return "\n".join(lines) + "\n"

    def vector_ir(self, name: str, outputs: Sequence, width: int, lanes: int, trig: tuple[int, int]) -> str:
        """The tape as LLVM IR of ``void name(const double *z, double *out)`` on ``lanes`` plants at once: input c
        of lane l at ``z[c * lanes + l]`` (``width`` inputs), output j at ``out[j * lanes + l]``; every operation of
        :meth:`scalar_source` in the same order on ``<lanes x double>`` vectors (one SIMD lane per plant), flagged
        ``contract`` as the scalar function's ``fastmath={"contract"}``, so each lane computes its scalar result
        bit for bit. ``trig`` as in :meth:`scalar_source`; other sines, cosines and square roots are not supported.
        """
        keep, outs = self._program(outputs)
        n_trig, at = trig
        vec = f"<{lanes} x double>"
        n_in = self.n_inputs

        def const(x: float) -> str:
            bits = f"0x{struct.unpack('<Q', struct.pack('<d', float(x)))[0]:016X}"
            return "<" + ", ".join([f"double {bits}"] * lanes) + ">"

        def ref(a) -> str:
            return const(a[1]) if isinstance(a, tuple) else (f"%i{a}" if a < n_in else f"%r{a}")

        lines = [f"define void @{name}(ptr noalias nocapture readonly %z, ptr noalias nocapture writeonly %out) {{",
                 "entry:"]
        for c in range(width):
            lines += [f"  %p{c} = getelementptr inbounds double, ptr %z, i64 {c * lanes}",
                      f"  %i{c} = load {vec}, ptr %p{c}, align 8"]
        for reg, f, args in keep:
            op = f.__name__
            if op in ("sin", "cos") and not isinstance(args[0], tuple) and args[0] < n_trig:
                c = at + args[0] + (n_trig if op == "cos" else 0)
                lines += [f"  %g{reg} = getelementptr inbounds double, ptr %z, i64 {c * lanes}",
                          f"  %r{reg} = load {vec}, ptr %g{reg}, align 8"]
            elif op in _IR_OPS:
                lines.append(f"  %r{reg} = {_IR_OPS[op]} contract {vec} " + ", ".join(ref(a) for a in args))
            else:
                raise NotImplementedError(f"the vector form of the tape's {op!r}")
        for j, (is_sym, x) in enumerate(outs):
            lines += [f"  %o{j} = getelementptr inbounds double, ptr %out, i64 {j * lanes}",
                      f"  store {vec} {ref(x) if is_sym else const(x)}, ptr %o{j}, align 8"]
        return "\n".join([*lines, "  ret void", "}"]) + "\n"

    def function(self, outputs: Sequence):
        """The evaluator of ``outputs`` (Syms or numbers): ``f(inputs) -> list of arrays``, the inputs a sequence of
        arrays of one shape (or numbers); only the operations the outputs need are kept.
        """
        keep, outs = self._program(outputs)
        n_in = self.n_inputs
        keep_alive = {x for is_sym, x in outs if is_sym}
        last: dict[int, int] = {}
        for k, (_, _, args) in enumerate(keep):
            for a in args:
                if not isinstance(a, tuple) and a >= n_in:
                    last[a] = k
        frees: list[list[int]] = [[] for _ in keep]
        for reg, k in last.items():
            if reg not in keep_alive:
                frees[k].append(reg)  # its last reader: the array can go (the working set stays in cache)
        # straight-line code: each register a preallocated buffer (a slot reused once its last reader ran)
        slot: dict[int, int] = {}
        free_slots: list[int] = []
        n_slots = 0
        for k, (reg, _, _) in enumerate(keep):
            for x in frees[k]:
                free_slots.append(slot[x])
            if free_slots:
                slot[reg] = free_slots.pop()
            else:
                slot[reg], n_slots = n_slots, n_slots + 1
        names = {f: f"_{f.__name__}" for _, f, _ in keep}
        lines = ["def evaluate(inputs, B):"]
        if n_in:
            lines.append("    " + ", ".join(f"r{i}" for i in range(n_in)) + f", = inputs[:{n_in}]")
        if n_slots:
            lines.append("    " + ", ".join(f"b{i}" for i in range(n_slots)) + ", = B")
        ref = {i: f"r{i}" for i in range(n_in)} | {reg: f"b{slot[reg]}" for reg, _, _ in keep}
        for reg, f, args in keep:
            text = ", ".join(repr(float(a[1])) if isinstance(a, tuple) else ref[a] for a in args)
            lines.append(f"    {names[f]}({text}, out=b{slot[reg]})")
        lines.append("    return [" + ", ".join(ref[x] if is_sym else f"{x!r}" for is_sym, x in outs) + "]")
        namespace = {name: f for f, name in names.items()}
        exec("\n".join(lines), namespace)  # noqa: S102 - code generated here from the tape's own operations
        code = namespace["evaluate"]
        pools: dict[tuple, list] = {}

        def evaluate(inputs: Sequence) -> list:
            """The outputs at ``inputs`` (arrays of one shape), buffers valid until the next call."""
            shape = np.shape(inputs[0])
            pool = pools.get(shape)
            if pool is None:
                pool = pools[shape] = [np.empty(shape) for _ in range(n_slots)]
            return [x if isinstance(x, np.ndarray) else np.full(shape, x) for x in code(inputs, pool)]

        program = keep
        evaluate.n_ops = len(program)
        return evaluate


_IR_OPS = {"add": "fadd", "subtract": "fsub", "multiply": "fmul", "divide": "fdiv", "negative": "fneg"}
_JIT_OPS = {"add": "{} + {}", "subtract": "{} - {}", "multiply": "{} * {}", "divide": "{} / {}", "negative": "-{}",
            "sin": "math.sin({})", "cos": "math.cos({})", "sqrt": "math.sqrt({})"}


class Sym:
    """A scalar on a :class:`Tape` (its register)."""

    __slots__ = ("tape", "i")

    def __init__(self, tape: Tape, i: int):
        self.tape, self.i = tape, i

    def __add__(self, o):
        return _add(self, o)

    def __radd__(self, o):
        return _add(o, self)

    def __sub__(self, o):
        return _sub(self, o)

    def __rsub__(self, o):
        return _sub(o, self)

    def __mul__(self, o):
        return _mul(self, o)

    def __rmul__(self, o):
        return _mul(o, self)

    def __truediv__(self, o):
        return _div(self, o)

    def __rtruediv__(self, o):
        return _div(o, self)

    def __neg__(self):
        return self.tape.record("neg", (self,))


def _tape(*xs) -> Tape | None:
    return next((x.tape for x in xs if isinstance(x, Sym)), None)


def _add(a, b):
    if not isinstance(a, Sym) and a == 0:
        return b
    if not isinstance(b, Sym) and b == 0:
        return a
    t = _tape(a, b)
    return a + b if t is None else t.record("add", (a, b))


def _sub(a, b):
    if not isinstance(b, Sym) and b == 0:
        return a
    if not isinstance(a, Sym) and a == 0:
        return -b
    t = _tape(a, b)
    return a - b if t is None else t.record("sub", (a, b))


def _mul(a, b):
    for x, y in ((a, b), (b, a)):
        if not isinstance(x, Sym):
            if x == 0:
                return 0.0
            if x == 1:
                return y
            if x == -1:
                return -y
    t = _tape(a, b)
    return a * b if t is None else t.record("mul", (a, b))


def _div(a, b):
    if not isinstance(a, Sym) and a == 0:
        return 0.0
    if not isinstance(b, Sym) and b == 1:
        return a
    t = _tape(a, b)
    return a / b if t is None else t.record("div", (a, b))


def sin(x):
    """Sin of a number or a :class:`Sym`."""
    return x.tape.record("sin", (x,)) if isinstance(x, Sym) else math.sin(x)


def cos(x):
    """Cos of a number or a :class:`Sym`."""
    return x.tape.record("cos", (x,)) if isinstance(x, Sym) else math.cos(x)


def sqrt(x):
    """Square root of a number or a :class:`Sym`."""
    return x.tape.record("sqrt", (x,)) if isinstance(x, Sym) else math.sqrt(x)
