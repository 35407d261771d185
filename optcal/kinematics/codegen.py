"""Opt-in generated C code for CasADi Functions, compiled once and cached on disk.

``compiled(fun)`` generates ``fun`` (and nothing else) as C with CasADi's CodeGenerator, compiles
it with the system C compiler into a shared library under the cache folder
(``$OPTCAL_CACHE``, empty or unset: ``~/.cache/optcal``), keyed by a hash of the generated
source, and loads it with ``casadi.external``. A second call (same process or later) reuses the
library. Nothing here trusts the compiler or the cache:

* **Built in the cache folder itself** (a private ``.build-*`` folder there, removed after), then
  renamed within it: atomic on every file system, also when the cache is on another one than
  ``$TMPDIR``; a concurrent build never leaves half a library.
* **A compiler that hangs** is stopped after :func:`compile_timeout` seconds
  (``$OPTCAL_COMPILE_TIMEOUT``, default :data:`COMPILE_TIMEOUT_S`; the whole process group, so
  no ``cc1`` is left running).
* **A library that agrees with the VM.** After it is built, the library is loaded and evaluated
  beside ``fun`` (CasADi's VM) at a fixed pseudo-random input; a library that does not load or
  disagrees (a compiler writing garbage) is a :class:`~optcal.errors.SolverError` (and removed),
  and the callers (:mod:`optcal.kinematics.blockmap`) fall back to the VM with one warning.
* **A checked library.** Only then does the library get its sidecar ``NAME.so.sha256`` (its size
  and SHA-256): a library whose sidecar is missing or does not match (never checked, or
  truncated by a full disk or a killed copy, which ``dlopen`` would turn into a SIGBUS) is never
  loaded: it is rebuilt. A library with a matching sidecar is loaded without building anything
  (the key comes from the generated code in memory) and without a second check.
* **An index for Functions of known origin.** Generating the code only to compute the key costs
  a few ms per kernel and process. A Function given an *identity* (:func:`set_identity`: a text
  that determines it, e.g. the serialization of the Function it was rewritten from and the
  rewriting module's source, :mod:`optcal.kinematics.hoist`; :func:`optcal.kinematics.blockmap.mapped`
  extends it to the maps) is looked up in an index file ``NAME_KEY.index`` of the cache (``KEY``:
  a hash of the identity, the name, CasADi's version and the flags) naming its library. The
  library is loaded from there when its sidecar matches and its inputs and outputs are those of
  the Function; anything else (no entry, a corrupt or stale one, a library gone or changed) takes
  the full path above, which writes the entry anew.
"""
from __future__ import annotations

import hashlib
import os
import shutil
import signal
import subprocess
import tempfile
import warnings
from functools import lru_cache
from pathlib import Path

import casadi as ca
import numpy as np

from ..errors import OptcalNotice, SolverError
from ..io_atomic import write_text_atomic

COMPILE_FLAGS = ("-O3", "-march=native", "-ffp-contract=off")
"""C compiler flags. Without floating-point contraction (fused multiply-add) an expression gives
the same bits in every Function it appears in, so a residual computed with or without its
Jacobian is identical and cost comparisons at one point never see a spurious difference
(no measurable cost on the paper robot's kernels)."""
COMPILE_TIMEOUT_S = 300.0
"""Seconds one compile may take (a robot's largest kernel compiles in about 15 s)."""
TIMEOUT_ENV = "OPTCAL_COMPILE_TIMEOUT"
PROBE_RTOL = 1e-9
"""Relative agreement of a loaded library with the VM at the probe input."""


def cache_dir() -> Path:
    """Folder holding compiled libraries (``$OPTCAL_CACHE``; empty or unset: ``~/.cache/optcal``)."""
    value = os.environ.get("OPTCAL_CACHE", "").strip()
    return Path(value) if value else Path.home() / ".cache" / "optcal"


def compile_timeout() -> float:
    """Seconds a compile may take (``$OPTCAL_COMPILE_TIMEOUT``, default :data:`COMPILE_TIMEOUT_S`)."""
    text = os.environ.get(TIMEOUT_ENV, "").strip()
    try:
        value = float(text) if text else COMPILE_TIMEOUT_S
    except ValueError:
        value = COMPILE_TIMEOUT_S
    return value if value > 0 else COMPILE_TIMEOUT_S


def compiler() -> str | None:
    """The C compiler to use (``$CC``, else cc/gcc/clang on PATH), or None."""
    path = os.environ.get("PATH")
    for cand in (os.environ.get("CC"), "cc", "gcc", "clang"):
        if cand and _which(cand, path):
            return cand
    return None


@lru_cache(maxsize=16)
def _which(command: str, path: str | None) -> str | None:
    """``shutil.which(command)`` on ``path``, once per process and ``$PATH`` (a PATH scan per kernel)."""
    return shutil.which(command, path=path)


def _sidecar(lib: Path) -> Path:
    return lib.with_name(lib.name + ".sha256")


def _fingerprint(path: Path) -> str:
    data = path.read_bytes()
    return f"{len(data)} {hashlib.sha256(data).hexdigest()}\n"


def library_ok(lib: Path) -> bool:
    """``lib`` exists and matches its sidecar (size and SHA-256): safe to load."""
    try:
        return lib.is_file() and _sidecar(lib).read_text() == _fingerprint(lib)
    except (OSError, UnicodeDecodeError):
        return False


def _run_compiler(cmd, log: Path, what: str, timeout: float) -> None:
    """Run ``cmd`` (its output into ``log``), stopping its whole process group after ``timeout`` s."""
    with open(log, "wb") as out:
        proc = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                start_new_session=True)
        try:
            code = proc.wait(timeout=timeout)
        except BaseException as exc:  # timeout, Ctrl-C: no compiler left running
            try:
                os.killpg(proc.pid, signal.SIGKILL)
            except OSError:
                pass
            proc.wait()
            if isinstance(exc, subprocess.TimeoutExpired):
                raise SolverError(f"compiling {what} timed out after {timeout:g} s "
                                  f"(${TIMEOUT_ENV} sets the limit)") from None
            raise
    if code != 0:
        last = log.read_text(errors="replace").strip().splitlines()[-1:]
        raise SolverError(f"compiling {what} failed: {last}")


def probe_values(n: int, salt: int = 0) -> np.ndarray:
    """``n`` fixed, well-spread values in ``(-1, 1)`` (an additive recurrence on the golden ratio):
    the inputs at which a rewritten or compiled Function is checked against the original, without
    ``numpy.random`` (20 ms of a command's start-up)."""
    k = np.arange(1, n + 1, dtype=float) + 1000.0 * salt
    return 2.0 * np.modf(k * 0.6180339887498949 + 0.5)[0] - 1.0


def _probe_inputs(fun: ca.Function) -> list:
    return [ca.DM(fun.sparsity_in(i), probe_values(fun.nnz_in(i), salt=i)) for i in range(fun.n_in())]


def _agrees(lib_fun: ca.Function, fun: ca.Function) -> bool:
    """``lib_fun`` and ``fun`` give the same outputs (within :data:`PROBE_RTOL`) at a probe input."""
    args = _probe_inputs(fun)
    got, want = lib_fun.call(args), fun.call(args)
    for a, b in zip(got, want):
        a, b = np.asarray(ca.DM(a).nonzeros()), np.asarray(ca.DM(b).nonzeros())
        if a.shape != b.shape or not np.allclose(a, b, rtol=PROBE_RTOL, atol=PROBE_RTOL * (1 + np.abs(b).max(initial=0))):
            return False
    return True


IDENTITY = "_optcal_identity"
"""Attribute of a casadi.Function holding its identity (:func:`set_identity`)."""
INDEX_FORMAT = "1"


def set_identity(fun: ca.Function, text: str) -> ca.Function:
    """Record that ``text`` determines ``fun`` entirely (its compiled library can be looked up by
    ``text``, without generating its code; module docstring). Returns ``fun``."""
    setattr(fun, IDENTITY, hashlib.sha256(text.encode()).hexdigest())
    return fun


def identity(fun: ca.Function) -> str | None:
    """The identity of ``fun`` (a hex digest) given by :func:`set_identity`, or None."""
    return getattr(fun, IDENTITY, None)


def _index_path(fun: ca.Function, cache: Path, flags) -> Path | None:
    ident = identity(fun)
    if ident is None:
        return None
    text = "\n".join((INDEX_FORMAT, ident, fun.name(), ca.__version__, " ".join(flags)))
    return cache / f"{fun.name()}_{hashlib.sha256(text.encode()).hexdigest()[:16]}.index"


def _signature(fun: ca.Function) -> tuple:
    return (fun.n_in(), fun.n_out(),
            tuple((fun.sparsity_in(i).size1(), fun.sparsity_in(i).size2(), fun.nnz_in(i)) for i in range(fun.n_in())),
            tuple((fun.sparsity_out(i).size1(), fun.sparsity_out(i).size2(), fun.nnz_out(i))
                  for i in range(fun.n_out())))


def _from_index(index: Path | None, fun: ca.Function) -> ca.Function | None:
    """The library that ``index`` names for ``fun``, loaded, or None (no entry, a corrupt one, a
    library missing, unfingerprinted, unloadable or of another signature)."""
    if index is None:
        return None
    try:
        name = index.read_text(encoding="ascii").strip()
        key = name[len(fun.name()) + 1:-3]  # NAME_KEY.so, KEY 16 hex digits (no regex: start-up)
        if name != f"{fun.name()}_{key}.so" or len(key) != 16 or key.strip("0123456789abcdef"):
            return None
        lib = index.parent / name
        if not library_ok(lib):
            return None
        out = ca.external(fun.name(), str(lib))
    except Exception:  # noqa: BLE001 - unreadable entry or library: the full path
        return None
    return out if _signature(out) == _signature(fun) else None


def _write_index(index: Path | None, lib: Path) -> None:
    if index is not None:
        try:
            write_text_atomic(index, lib.name + "\n")
        except OSError:
            pass  # an unwritable cache: the next run takes the full path again


_announced = []


def _announce(folder) -> None:
    """Once per process, before the first compile: say what the pause is (issue 22 item 12)."""
    if not _announced:
        _announced.append(True)
        warnings.warn(f"compiling the generated C kinematics for this robot (first run only, typically "
                      f"5-15 s; cached in {folder})", OptcalNotice, stacklevel=3)


def compiled(fun: ca.Function, flags: tuple[str, ...] = COMPILE_FLAGS, timeout: float | None = None) -> ca.Function:
    """A compiled twin of ``fun`` (same name, inputs and outputs), checked against ``fun``.

    Parameters
    ----------
    fun : casadi.Function
    flags : tuple of str
        Compiler flags (part of the cache key).
    timeout : float, optional
        Seconds the compile may take (default :func:`compile_timeout`).

    Raises
    ------
    SolverError
        No C compiler, the compile failed or timed out, or the library does not load or does
        not agree with ``fun``.
    """
    cc = compiler()
    if cc is None:
        raise SolverError("compiled kinematics need a C compiler (set CC or install gcc)")
    cache = cache_dir()
    index = _index_path(fun, cache, flags)
    out = _from_index(index, fun)
    if out is not None:
        return out
    src_name = f"{fun.name()}.c"
    gen = ca.CodeGenerator(src_name, {"with_header": False})
    gen.add(fun)
    # the key: the generated code (in memory, CasADi's version for the file's fixed preamble) and the flags
    key = hashlib.sha256("\n".join((gen.dump(), ca.__version__, " ".join(flags))).encode()).hexdigest()[:16]
    lib = cache / f"{fun.name()}_{key}.so"
    if library_ok(lib):  # built, checked against the VM and fingerprinted by an earlier call
        try:
            out = ca.external(fun.name(), str(lib))
            _write_index(index, lib)
            return out
        except Exception:  # noqa: BLE001 - unloadable after all: rebuilt below
            pass
    _build(gen, src_name, lib, cc, flags, compile_timeout() if timeout is None else timeout)
    try:
        out = ca.external(fun.name(), str(lib))
        good = _agrees(out, fun)
        why = "disagrees with the CasADi VM"
    except Exception as exc:  # noqa: BLE001 - whatever the compiler wrote, it is not a library of fun
        good, why = False, f"does not load ({(str(exc).strip().splitlines() or [type(exc).__name__])[-1]})"
    if not good:
        lib.unlink(missing_ok=True)  # not kept: the next run builds it again
        raise SolverError(f"compiled {fun.name()} {why}")
    try:  # the fingerprint last: a library with one has loaded and agreed with the VM
        write_text_atomic(_sidecar(lib), _fingerprint(lib))
    except OSError:
        pass  # an unwritable cache: the next run builds it again
    else:
        _write_index(index, lib)
    return out


def _build(gen, src_name: str, lib: Path, cc: str, flags: tuple[str, ...], timeout: float) -> None:
    """Compile ``gen``'s code into ``lib``: in a private folder of the cache, then renamed into place."""
    cache = lib.parent
    try:
        cache.mkdir(parents=True, exist_ok=True)
        build = Path(tempfile.mkdtemp(prefix=".build-", dir=cache))
    except OSError as exc:
        raise SolverError(f"cache folder '{cache}' for compiled kinematics: {exc.strerror}") from None
    try:
        _sidecar(lib).unlink(missing_ok=True)  # a stale fingerprint never vouches for the new library
        gen.generate(str(build) + os.sep)
        tmp_lib = build / lib.name
        cmd = [cc, *flags, "-fPIC", "-shared", str(build / src_name), "-o", str(tmp_lib)]
        _announce(cache)
        _run_compiler(cmd, build / "cc.log", lib.name.rsplit("_", 1)[0], timeout)
        os.replace(tmp_lib, lib)  # within the cache folder: atomic
    except OSError as exc:
        raise SolverError(f"compiling {lib.name} in '{cache}': {exc.strerror or exc}") from None
    finally:
        shutil.rmtree(build, ignore_errors=True)
