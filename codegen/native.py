"""Native code: generate C for CasADi Functions, build it with the system compiler into a cached,
signed shared library, and load it back (``casadi.external``).

Used by the integrators (whole trajectories as native code), :func:`compile_shared` (a compiled
model running native code) and the C export.
"""

from __future__ import annotations

import dataclasses
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import casadi as ca

from camber.symbolic.errors import CamberError

from .compiled import CompiledModel

__all__ = ["find_compiler", "compile_function", "compile_functions", "compile_shared"]


def find_compiler() -> str:
    """The C compiler to use ($CC, then cc, gcc, clang); CamberError if there is none."""
    for c in [os.environ.get("CC")] + ["cc", "gcc", "clang"]:
        if c and shutil.which(c.split()[0]):
            return c
    raise CamberError("no C compiler found (set CC, or install gcc or clang)")


def _library(functions: list[ca.Function], flags: str = "-O2") -> Path:
    """Generate C for ``functions`` into one file and build it into a cached shared library."""
    import hashlib

    from .cache import _entry, cache_dir, load_verified, store_verified

    cc = find_compiler()
    with tempfile.TemporaryDirectory() as tmp:
        cg = ca.CodeGenerator("camber_native.c", {"casadi_real": "double"})
        for f in functions:
            cg.add(f)
        cg.generate(tmp + os.sep)
        code = (Path(tmp) / "camber_native.c").read_text()
    key = hashlib.sha256((code + "|" + cc + "|" + flags).encode()).hexdigest()
    # The library is a signed, hash-checked cache entry: a planted or swapped .so is reported,
    # deleted and rebuilt, never loaded.
    if load_verified("native", key) is None:
        with tempfile.TemporaryDirectory() as tmp:
            src = Path(tmp) / "camber_native.c"
            src.write_text(code, encoding="utf-8")
            out = Path(tmp) / "camber_native.so"
            ccache = [shutil.which("ccache")] if shutil.which("ccache") else []
            cmd = ccache + cc.split() + flags.split() + ["-fPIC", "-shared", "-o", str(out), str(src), "-lm"]
            proc = subprocess.run(cmd, capture_output=True, text=True)
            if proc.returncode != 0:
                last = proc.stderr.strip().splitlines()[-1] if proc.stderr.strip() else f"exit {proc.returncode}"
                raise CamberError(f"compiling generated C ({len(functions)} function(s)) with {cc} failed: {last}")
            store_verified("native", key, {"camber_native.so": out.read_bytes(), "camber_native.c": code.encode()})
        if load_verified("native", key) is None:
            raise CamberError(f"cannot store the compiled library in the cache {cache_dir() / 'native'}")
    return _entry("native", key) / "camber_native.so"


def compile_function(f: ca.Function, flags: str = "-O2") -> ca.Function:
    """``f`` as native code (generated C, system compiler, cached), loaded with ``casadi.external``."""
    return ca.external(f.name(), str(_library([f], flags)))


def compile_functions(functions: list[ca.Function], flags: str = "-O2") -> list[ca.Function]:
    """``functions`` as native code from one shared library (generated C, system compiler,
    cached by a hash of the code and flags), each loaded with ``casadi.external``."""
    lib = str(_library(list(functions), flags))
    return [ca.external(f.name(), lib) for f in functions]


def compile_shared(cm: CompiledModel, *, flags: str = "-O2") -> CompiledModel:
    """Build the model's functions as native code and load them back (``casadi.external``).

    The generated C is compiled with the system compiler (gcc or clang, ``-O2`` by default,
    ``ccache`` when present) into a shared library cached in ``$CAMBER_CACHE_DIR/native`` by a hash
    of the code and flags.  Returns a :class:`CompiledModel` with the same interface whose
    functions run native code; its fixed-step simulations compile the whole lifted trajectory to C
    (one native call per simulation).  CVODES keeps the right-hand side in CasADi's VM (it needs
    derivatives), as do the one-off static-equilibrium helpers.  A missing compiler or a failed
    build is a CamberError.
    """
    keep_vm = ("forcing", "contact_forcing")
    fns = {k: v for k, v in cm.functions.items() if k not in keep_vm}
    lib = _library([ca.Function(f"camber_{k}", f.sx_in(), f.call(f.sx_in()), f.name_in(), f.name_out())
                    for k, f in fns.items()], flags)
    native = {k: ca.external(f"camber_{k}", str(lib)) for k in fns}
    native.update({k: cm.functions[k] for k in keep_vm})
    out = dataclasses.replace(cm, functions=native, info=dict(cm.info, native=str(lib)), memo={}, vm=None)
    out.vm = cm
    return out
