"""Evaluation of per-pose CasADi Functions over any number of poses in fixed-size blocks.

A ``Function.map(M)`` built for every new pose count ``M`` costs time and memory proportional to
``M`` (about 5 s and 1.6 GB at 600,000 poses). Here a per-pose Function is mapped once per
*block size* (:data:`BLOCK_SIZES`), and ``M`` poses are covered by full blocks of the larger sizes
and a tail of blocks of the smallest (the last one padded by repeating a pose; padded outputs are
discarded), so a few maps serve every pose count. Maps are cached in a bounded LRU cache
(:data:`CACHE_SIZE` entries); with the ``'c'`` engine each map is generated C code compiled once
and cached on disk (:func:`optcal.kinematics.codegen.compiled`).

The engine (``'c'`` generated C, ``'vm'`` CasADi's virtual machine) is chosen once per process by
:func:`default_engine`: ``'c'`` when a C compiler is found and a test compile works (within
:data:`PROBE_TIMEOUT_S`), else ``'vm'``; ``$OPTCAL_ENGINE`` (``c`` or ``vm``) overrides the
choice. A compiler that is there but fails (hangs, errors, writes a library that does not load
or disagrees with the VM, :func:`optcal.kinematics.codegen.compiled`) means the VM, with one
warning per process (:func:`fallback_warning`), never an error.

Inputs and outputs are flat numpy arrays in CasADi's column-major layout: a mapped input of ``k``
values per pose is the C-order ravel of an ``(M, k)`` array, and output ``i`` holds
``nnz_out(i)`` values per pose, pose after pose. Each block's inputs are copied into, and its outputs read from, numpy buffers
bound to CasADi FunctionBuffers (no DM conversion); bound buffers are kept per thread and reused
by later calls (a call in progress holds its own, so nested or concurrent calls never share).
"""
from __future__ import annotations

import os
import threading
import warnings
from collections import OrderedDict
from functools import lru_cache

import numpy as np

from ..errors import OptcalWarning, SolverError
from .codegen import compile_timeout, compiled, compiler, identity, set_identity

BLOCK_SIZES = (64, 256, 1024)
"""Block sizes in poses: full blocks of the larger sizes, then the tail in blocks of the smallest."""
CACHE_SIZE = 64
"""Mapped Functions kept (per process); the least recently used is dropped beyond it."""
OWN_BUFFERS = 16
"""A :class:`BoundBlocks` of at most this many blocks gives every block its own FunctionBuffer."""
IDLE_BOUND = 4
"""Dropped :class:`BoundBlocks` kept for reuse per pose count, and pose counts kept."""
ENGINES = ("c", "vm")
PROBE_TIMEOUT_S = 30.0
"""Seconds the test compile of :func:`default_engine` may take (a hanging compiler: the VM)."""

_cache: OrderedDict = OrderedDict()
_lock = threading.Lock()
_engine: list = []
_warned: list = []


def fallback_warning(exc) -> None:
    """One warning per process that generated C is not used (``exc``: why)."""
    if not _warned:
        _warned.append(str(exc))
        warnings.warn(OptcalWarning(f"generated C kernels unavailable ({str(exc).splitlines()[0]}); "
                                    f"using the CasADi VM (slower, same results)"), stacklevel=2)


def plan(m: int, sizes=None) -> list[tuple[int, int, int]]:
    """Blocks covering ``m`` poses: ``[(start, stop, block_size), ...]``, largest sizes first,
    the tail in blocks of the smallest size; only the last block may be short (it is padded when
    evaluated). ``sizes`` defaults to :data:`BLOCK_SIZES`."""
    sizes = sorted(BLOCK_SIZES if sizes is None else sizes, reverse=True)
    out, a = [], 0
    for size in sizes[:-1]:
        while m - a >= size:
            out.append((a, a + size, size))
            a += size
    small = sizes[-1]
    while a < m:
        out.append((a, min(a + small, m), small))
        a += small
    return out


def default_engine() -> str:
    """The engine of this process (``'c'`` or ``'vm'``, see the module docstring), decided once."""
    if not _engine:
        choice = os.environ.get("OPTCAL_ENGINE", "").strip().lower()
        if choice not in ENGINES:
            choice = "c" if _compiler_works() else "vm"
        _engine.append(choice)
    return _engine[0]


def _compiler_works() -> bool:
    import casadi as ca

    if compiler() is None:  # no compiler at all: the VM, nothing to warn about
        return False
    x = ca.SX.sym("x")
    try:
        probe = set_identity(ca.Function("optcal_probe", [x], [2 * x]), "optcal_probe: x -> 2 x")  # found in the index
        probe = compiled(probe, timeout=min(PROBE_TIMEOUT_S, compile_timeout()))
        if float(probe(1.5)) == 3.0:
            return True
        raise SolverError("the test kernel gives a wrong value")
    except Exception as exc:  # noqa: BLE001 - any failure to build or load: use the VM
        fallback_warning(exc)
        return False


def mapped(fun, block: int, shared: tuple, engine: str):
    """``fun.map(block)`` with the inputs ``shared`` not repeated, cached (bounded LRU).

    With ``engine='c'`` the map is compiled (falls back to the VM map when compiling fails).
    """
    key = (fun, int(block), tuple(shared), engine)
    with _lock:
        hit = _cache.get(key)
        if hit is not None:
            _cache.move_to_end(key)
            return hit
    out = fun.map(f"{fun.name()}_blk{block}", "serial", int(block), list(shared), [])
    if identity(fun) is not None:  # the map of a Function of known origin: found in the kernel index
        set_identity(out, f"{identity(fun)} serial map of {int(block)}, shared {tuple(shared)}")
    if engine == "c":
        try:
            out = compiled(out)
        except SolverError as exc:
            fallback_warning(exc)
    with _lock:
        _cache[key] = out
        while len(_cache) > CACHE_SIZE:
            _cache.popitem(last=False)
    return out


@lru_cache(maxsize=CACHE_SIZE)
def block_call(fun, shared=(1,), engine: str | None = None, outputs=None) -> "BlockCall":
    """A shared :class:`BlockCall` (its idle buffers are reused by every caller of ``fun``)."""
    return BlockCall(fun, shared, engine, outputs)


def cache_size() -> int:
    """Number of mapped Functions currently cached."""
    return len(_cache)


class BlockCall:
    """Evaluate a per-pose Function over ``M`` poses in blocks (see the module docstring).

    Parameters
    ----------
    fun : casadi.Function
        Per-pose Function.
    shared : tuple of int
        Inputs common to every pose (e.g. the parameter vector); the others are per pose.
    engine : {'c', 'vm'}, optional
        Default :func:`default_engine`.
    outputs : sequence of int, optional
        Outputs to compute (default all); the others are not written.
    """

    def __init__(self, fun, shared=(1,), engine: str | None = None, outputs=None):
        self.fun = fun
        self.shared = tuple(shared)
        self.engine = default_engine() if engine is None else engine
        self.outputs = tuple(range(fun.n_out())) if outputs is None else tuple(outputs)
        self.nnz_in = [fun.nnz_in(i) for i in range(fun.n_in())]
        self.nnz_out = [fun.nnz_out(i) for i in range(fun.n_out())]
        self._local = threading.local()  # idle bound buffers per thread, reused across calls
        self._idle: dict = {}  # pose count -> parts of dropped BoundBlocks (keep_bound)
        self._idle_lock = threading.Lock()

    def prepare(self, m: int) -> None:
        """Build (or load) the maps that ``m`` poses need, ahead of the first evaluation."""
        for block in {b for _, _, b in plan(m)}:
            mapped(self.fun, block, self.shared, self.engine)

    def blocks(self, m: int, args, sizes=None):
        """Yield ``(start, stop, outs)`` per block, ``outs[i]`` the flat values of output
        ``self.outputs[i]`` for poses ``start:stop`` (views valid until the next block)."""
        args = [np.ascontiguousarray(a, dtype=float).ravel() for a in args]
        for i, a in enumerate(args):
            want = self.nnz_in[i] * (1 if i in self.shared else m)
            if a.size != want:
                raise ValueError(f"{self.fun.name()}: input {i} has {a.size} values, expected {want}")
        held = []
        try:
            for start, stop, block in plan(m, sizes):
                bound = self._take(block, held)
                buf, run, ins, outs = bound
                n = stop - start
                for i, a in enumerate(args):
                    k = self.nnz_in[i]
                    if i in self.shared:
                        ins[i][:] = a
                        continue
                    ins[i][: n * k] = a[start * k: stop * k]
                    if n < block:  # pad with the last pose (finite, discarded)
                        ins[i][n * k:].reshape(block - n, k)[:] = a[(stop - 1) * k: stop * k]
                run()
                if buf.ret() != 0:
                    raise FloatingPointError(f"evaluation of {self.fun.name()} failed")
                yield start, stop, [outs[j][: n * self.nnz_out[o]] for j, o in enumerate(self.outputs)]
        finally:
            self._give_back(held)

    def _take(self, block, held):
        """Bound buffers for ``block`` poses: this thread's idle set, else a new one."""
        for b in held:
            if b[0] == block:
                return b[1]
        pool = getattr(self._local, "pool", None)
        if pool is None:
            pool = self._local.pool = {}
        free = pool.setdefault(block, [])
        bound = free.pop() if free else self._buffers(block)
        held.append((block, bound))
        return bound

    def _give_back(self, held):
        pool = self._local.pool
        for block, bound in held:
            pool[block].append(bound)

    def _buffers(self, block):
        fun = mapped(self.fun, block, self.shared, self.engine)
        buf, run = fun.buffer()
        ins = {i: np.empty(self.nnz_in[i] * (1 if i in self.shared else block)) for i in range(len(self.nnz_in))}
        for i, a in ins.items():
            buf.set_arg(i, memoryview(a))
        outs = [np.empty(self.nnz_out[o] * block) for o in self.outputs]
        for j, o in enumerate(self.outputs):
            buf.set_res(o, memoryview(outs[j]))
        return buf, run, ins, outs

    def idle_bound(self, m: int):
        """The shared inputs and FunctionBuffers a dropped :class:`BoundBlocks` of ``m`` poses left
        (:meth:`keep_bound`), or None: a study builds a problem per trial and entry, all of one
        pose count, so binding re-points buffers instead of creating them."""
        with self._idle_lock:
            free = self._idle.get(int(m))
            return free.pop() if free else None

    def keep_bound(self, m: int, parts) -> None:
        """Keep ``parts`` of a dropped :class:`BoundBlocks` for the next :meth:`bind` of ``m`` poses
        (at most :data:`IDLE_BOUND` per pose count, for the :data:`IDLE_BOUND` latest counts)."""
        with self._idle_lock:
            free = self._idle.pop(int(m), [])
            if len(free) < IDLE_BOUND:
                free.append(parts)
            self._idle[int(m)] = free
            while len(self._idle) > IDLE_BOUND:
                self._idle.pop(next(iter(self._idle)))

    def bind(self, m: int, args: dict) -> "BoundBlocks":
        """Buffers for ``m`` poses with the per-pose inputs ``args`` (``{index: array}``) fixed,
        so that an evaluation only writes the shared inputs (see :class:`BoundBlocks`)."""
        return BoundBlocks(self, m, args)

    def __call__(self, m: int, *args) -> list[np.ndarray]:
        """Flat outputs for all ``m`` poses (``nnz_out * m`` values each)."""
        full = [np.empty(self.nnz_out[o] * m) for o in self.outputs]
        for start, stop, outs in self.blocks(m, args):
            for j, o in enumerate(self.outputs):
                k = self.nnz_out[o]
                full[j][start * k: stop * k] = outs[j]
        return full


class BoundBlocks:
    """A :class:`BlockCall` bound to fixed per-pose inputs (a calibration problem's joint values
    and measurements). Up to :data:`OWN_BUFFERS` blocks, every block has its own FunctionBuffer,
    pointed once, here, at its slice of the inputs and of one array per output (an evaluation
    only copies the shared inputs and runs; :meth:`views` reads all outputs in place); beyond
    that, one FunctionBuffer per block size, pointed at each block's slice in turn (one buffer
    per block cost 2.6 s at 10^6 poses). The short last block reads a padded
    copy. All blocks share one array per shared input. Not thread-safe: use one per thread.
    """

    def __init__(self, call: BlockCall, m: int, args: dict):
        self.call, self.m = call, int(m)
        nnz_in, shared = call.nnz_in, call.shared
        self.shared = {i: np.zeros(nnz_in[i]) for i in shared}
        fixed = {i: np.ascontiguousarray(a, dtype=float).ravel() for i, a in args.items()}
        for i, a in fixed.items():
            if i in shared or a.size != nnz_in[i] * m:
                raise ValueError(f"{call.fun.name()}: input {i} has {a.size} values, expected {nnz_in[i] * m}")
        self._fixed = fixed
        self._nnz = [call.nnz_out[o] for o in call.outputs]
        blocks = plan(m)
        own = len(blocks) <= OWN_BUFFERS
        idle = call.idle_bound(self.m)  # buffers of a BoundBlocks of as many poses that is gone
        if idle is not None:
            self.shared, self._buffers = idle
        else:
            self._buffers = {}
        self._blocks = []
        self._pinned = []  # the input slices the buffers point at
        if own and "flat" not in self._buffers:  # own buffers write into one array per output
            self._buffers["flat"] = [np.empty(k * (blocks[-1][0] + blocks[-1][2] if blocks else 0)) for k in self._nnz]
        flat = self._buffers.get("flat")
        for start, stop, block in blocks:
            key = (start if own else 0, block)
            if key not in self._buffers:
                self._buffers[key] = self._buffer(block, None if flat is None else
                                                  [f[start * k: (start + block) * k] for f, k in zip(flat, self._nnz)])
            views = []
            for i, a in fixed.items():
                k = nnz_in[i]
                piece = a[start * k: stop * k]
                if stop - start < block:  # pad with the last pose (finite, discarded)
                    piece = np.concatenate([piece, np.tile(a[(stop - 1) * k: stop * k], block - (stop - start))])
                views.append((i, memoryview(piece)))
            buf, run, outs = self._buffers[key]
            if own:  # pointed once; nothing to set per evaluation (the views stay referenced)
                for i, view in views:
                    buf.set_arg(i, view)
                self._pinned.extend(views)
                views = []
            n = stop - start
            self._blocks.append((start, stop, buf, run, views, [o[: n * k] for o, k in zip(outs, self._nnz)]))

    def __del__(self):
        try:
            self.call.keep_bound(self.m, (self.shared, self._buffers))
        except Exception:  # interpreter shutdown, or built only partly
            pass

    def _buffer(self, block, outs=None):
        call = self.call
        buf, run = mapped(call.fun, block, call.shared, call.engine).buffer()
        for i, a in self.shared.items():
            buf.set_arg(i, memoryview(a))
        outs = [np.empty(call.nnz_out[o] * block) for o in call.outputs] if outs is None else outs
        for j, o in enumerate(call.outputs):
            buf.set_res(o, memoryview(outs[j]))
        return buf, run, outs

    def _run(self, buf, run, views):
        for i, view in views:
            buf.set_arg(i, view)
        run()
        if buf.ret() != 0:
            raise FloatingPointError(f"evaluation of {self.call.fun.name()} failed")

    def _set_shared(self, shared_values: dict) -> None:
        for i, v in shared_values.items():
            self.shared[i][:] = np.asarray(v, dtype=float).ravel()

    def blocks(self, shared_values: dict):
        """Yield ``(start, stop, outs)`` like :meth:`BlockCall.blocks` for the shared inputs
        ``{index: array}`` (views valid until the next block)."""
        self._set_shared(shared_values)
        for start, stop, buf, run, views, outs in self._blocks:
            self._run(buf, run, views)
            yield start, stop, outs

    def views(self, shared_values: dict) -> list[np.ndarray]:
        """Flat outputs for all poses, views valid until the next evaluation when every block has
        its own buffer (else new arrays); ``shared_values`` None: :attr:`shared` as it is."""
        flat = self._buffers.get("flat")
        if flat is None:
            return self(shared_values if shared_values is not None else self.shared)
        if shared_values is not None:
            self._set_shared(shared_values)
        for _, _, buf, run, views, _ in self._blocks:
            self._run(buf, run, views)
        return [f[: k * self.m] for f, k in zip(flat, self._nnz)]

    def __call__(self, shared_values: dict) -> list[np.ndarray]:
        """Flat outputs for all poses (new arrays)."""
        self._set_shared(shared_values)
        if len(self._blocks) == 1:
            _, _, buf, run, views, outs = self._blocks[0]
            self._run(buf, run, views)
            return [o.copy() for o in outs]
        full = [np.empty(k * self.m) for k in self._nnz]
        for start, stop, buf, run, views, outs in self._blocks:
            self._run(buf, run, views)
            for f, o, k in zip(full, outs, self._nnz):
                f[start * k: stop * k] = o
        return full


class SmallCall:
    """Evaluate a one-input, one-output Function on numpy arrays through a FunctionBuffer (no DM
    conversion: a few microseconds). The returned array is reused by the next call. Not
    thread-safe: use one per thread. ``out``: the array it writes into (``nnz_out(0)`` floats)."""

    def __init__(self, fun, out=None):
        self.fun = fun
        self._buf, self._run = fun.buffer()
        self._in = np.zeros(fun.nnz_in(0))
        self._out = np.zeros(fun.nnz_out(0)) if out is None else out  # e.g. a BoundBlocks' shared input
        self._buf.set_arg(0, memoryview(self._in))
        self._buf.set_res(0, memoryview(self._out))

    def __call__(self, x) -> np.ndarray:
        self._in[:] = np.asarray(x, dtype=float).ravel()
        self._run()
        if self._buf.ret() != 0:
            raise FloatingPointError(f"evaluation of {self.fun.name()} failed")
        return self._out
