"""CasADi functions compiled to machine code, where a C compiler is at hand, and called without
the conversion to CasADi's matrix type (:class:`Buffered`).

CasADi evaluates an SX function in its virtual machine, a few nanoseconds an instruction; the
same function written out as C (CasADi's code generator) and compiled runs several times faster
and computes the same operations in the same order, so the same numbers (no fast-math: measured
bit-identical on the ball's node Hessian, 28 926 instructions, 0.45 ms a node in the virtual
machine against 0.07 ms compiled at -O0, after 2 s of compiling).  The book compiles the few
small functions that an IPOPT solve evaluates at every node and every iteration
(:mod:`rollingrobots.direct_derivatives`), once per kernel: :func:`jit` keeps what it compiled,
keyed by the function's serialisation, so the solves that follow reuse it.

Without a C compiler (``ROLLINGROBOTS_JIT=0``, or none of ``cc``/``gcc`` on the path) the
function is returned as it is and evaluated by the virtual machine: the same numbers, slower.
"""

from __future__ import annotations

import atexit
import hashlib
import os
import shutil
import tempfile
import threading

import numpy as np

__all__ = ["jit", "compiler", "JIT_FLAGS", "Buffered", "NodeMap"]

#: Optimisation of the compiled code.  -O0 compiles the ball's node Hessian in about 2 s and runs
#: it 4 times faster than the virtual machine; -O1 runs 11 times faster but compiles for 10 s,
#: which a chapter's few dozen solves do not earn back (measured on this machine's gcc 12).
JIT_FLAGS = ("-O0",)

_compiled: dict = {}
_directory: list = []


def compiler() -> str | None:
    """The C compiler :func:`jit` uses (``cc`` or ``gcc`` on the path), or None: none found, or
    ``ROLLINGROBOTS_JIT=0`` in the environment.

    >>> import os
    >>> os.environ["ROLLINGROBOTS_JIT"] = "0"; compiler() is None
    True
    >>> del os.environ["ROLLINGROBOTS_JIT"]
    """
    if os.environ.get("ROLLINGROBOTS_JIT", "1") == "0":
        return None
    for name in ("cc", "gcc"):
        path = shutil.which(name)
        if path:
            return path
    return None


def jit(function):
    """``function`` (a CasADi SX Function) compiled (:data:`JIT_FLAGS`), or ``function`` itself
    when :func:`compiler` finds none.  Compiled once per process for each distinct function.

    >>> import casadi as ca, numpy as np
    >>> x = ca.SX.sym("x", 2)
    >>> f = ca.Function("f", [x], [ca.sin(x[0]) * x[1]])
    >>> float(jit(f)(np.array([0.5, 2.0]))) == float(f(np.array([0.5, 2.0])))
    True
    """
    import casadi as ca

    cc = compiler()
    if cc is None:
        return function
    key = hashlib.sha1(function.serialize().encode()).hexdigest()
    if key not in _compiled:
        if not _directory:
            _directory.append(tempfile.mkdtemp(prefix="rollingrobots-jit-"))
            atexit.register(shutil.rmtree, _directory[0], ignore_errors=True)
        xin = function.sx_in()
        _compiled[key] = ca.Function(
            function.name(), xin, function.call(xin), function.name_in(), function.name_out(),
            # the directory goes at exit with everything in it (CasADi's own clean-up would come
            # after, and warn that the files are gone)
            {"jit": True, "compiler": "shell", "jit_name": f"f{key[:12]}", "jit_cleanup": False,
             "jit_options": {"compiler": cc, "flags": list(JIT_FLAGS), "cleanup": False,
                             "directory": _directory[0] + os.sep}})
    return _compiled[key]


class Buffered:
    """A CasADi Function called through its buffer interface (``Function.buffer()``): the
    arguments are copied into arrays it reads and the outputs read from arrays it writes, without
    the conversion to and from ``casadi.DM`` (~80 us a call, against the few microseconds to
    tens of microseconds of work of the book's small right-hand sides).  ``f(*args)`` returns each
    output dense (a new array, as ``np.asarray(DM)`` gives it: the same numbers);
    ``f.nonzeros(*args)`` each output's structural nonzeros (new 1-D arrays), which for a dense
    column is the column itself.

    >>> import casadi as ca, numpy as np
    >>> x = ca.SX.sym("x", 2)
    >>> f = ca.Function("f", [x], [ca.vertcat(x[0] * x[1], ca.sin(x[0])), ca.diag(x)])
    >>> b = Buffered(f)
    >>> all(np.array_equal(u, np.asarray(v)) for u, v in zip(b([0.5, 2.0]), f([0.5, 2.0])))
    True
    >>> b.nonzeros([0.5, 2.0])[1]
    array([0.5, 2. ])
    """

    def __init__(self, fn):
        self.function = fn                       # the buffer refers to it: keep it alive
        self._args = [np.zeros(fn.nnz_in(k)) for k in range(fn.n_in())]
        self._res = [np.zeros(fn.nnz_out(k)) for k in range(fn.n_out())]
        self._buffer, self._evaluate = fn.buffer()
        for k, a in enumerate(self._args):
            self._buffer.set_arg(k, memoryview(a))
        for k, r in enumerate(self._res):
            self._buffer.set_res(k, memoryview(r))
        self._scatter = []
        for k in range(fn.n_out()):
            sp = fn.sparsity_out(k)
            rows, cols = (np.asarray(v) for v in sp.get_triplet())
            self._scatter.append(((sp.size1(), sp.size2()), rows, cols))

    def nonzeros(self, *args) -> list:
        for a, v in zip(self._args, args):
            a[:] = np.ravel(v)
        self._evaluate()
        return [r.copy() for r in self._res]

    def __call__(self, *args) -> list:
        out = []
        for r, (shape, rows, cols) in zip(self.nonzeros(*args), self._scatter):
            M = np.zeros(shape)
            M[rows, cols] = r
            out.append(M)
        return out


class NodeMap:
    """A CasADi Function of columns (one output) evaluated at N nodes: compiled (:func:`jit`),
    mapped over the nodes (``Function.map``: a loop in C, no Python loop over nodes) and called
    through :class:`Buffered`.  ``shared`` names the inputs that are the same at every node (a
    parameter vector), passed once.

    ``f(N, *args)``: ``args[k]`` of shape (N, n_k) (any shape whose rows are the nodes, flattened
    row by row) or, if shared, (n_k,); returns the output (N, m), row k the output at node k.

    The maps have sizes 1, 2, 4, ..., ``LARGEST_MAP`` nodes, and N nodes go through the
    binary decomposition of N (300 = 256 + 32 + 8 + 4): a map and its buffers made for every N
    that an adapting mesh brings cost more to set up (milliseconds) than the calls themselves.

    >>> import casadi as ca, numpy as np
    >>> x, p = ca.SX.sym("x", 2), ca.SX.sym("p")
    >>> F = ca.Function("f", [x, p], [ca.vertcat(p * x[0] * x[1], x[0] + x[1])])
    >>> f = NodeMap(F, shared=[1])
    >>> f(3, np.arange(6.0).reshape(3, 2), [2.0])
    array([[ 0.,  1.],
           [12.,  5.],
           [40.,  9.]])
    """

    #: the largest map (nodes per call); more nodes take several calls
    LARGEST_MAP = 256

    def __init__(self, function, shared=()):
        if function.n_out() != 1 or any(function.size2_in(k) != 1 for k in range(function.n_in())):
            raise ValueError(f"NodeMap: {function.name()} must take columns and return one output")
        self.function = jit(function)
        self.shared = sorted(shared)
        self.m = function.nnz_out(0)
        # the buffers of a map are written at every call: one set per thread
        self._local = threading.local()

    def _map(self, size: int) -> Buffered:
        maps = self._local.__dict__.setdefault("maps", {})
        if size not in maps:
            maps[size] = Buffered(self.function.map(f"{self.function.name()}_{size}", "serial", size,
                                                    self.shared, []))
        return maps[size]

    def __call__(self, N: int, *args) -> np.ndarray:
        rows = [np.ravel(a) if k in self.shared else np.reshape(a, (N, -1)) for k, a in enumerate(args)]
        out = np.empty((N, self.m))
        start = 0
        while start < N:
            size = min(self.LARGEST_MAP, 1 << ((N - start).bit_length() - 1))
            part = self._map(size).nonzeros(*(a if k in self.shared else a[start:start + size]
                                              for k, a in enumerate(rows)))[0]
            out[start:start + size] = part.reshape(size, self.m)
            start += size
        return out
