"""The MKL runtime library that has PARDISO, loaded once (through ``pypardiso``, which finds
it; :func:`mkl_runtime` points it at the ``mkl`` wheel's library first)."""
from __future__ import annotations

import glob
import os
import site
import sys

_lib = None          # (pardiso function, MKL_Set_Num_Threads, handle type) once loaded


def available() -> bool:
    """True when the MKL runtime with PARDISO can be loaded."""
    try:
        library()
    except (ImportError, OSError, AttributeError):
        return False
    return True


def mkl_runtime() -> str | None:
    """The MKL runtime library the ``mkl`` wheel installs (``<prefix>/lib/libmkl_rt.so.N``, or
    ``Library/bin/mkl_rt.N.dll`` on Windows), found by listing those two folders, else ``None``.
    Without it pypardiso runs ``ctypes.util.find_library`` (a compiler or ``ldconfig``
    subprocess) and then globs the whole installation tree recursively."""
    for base in (sys.prefix, site.USER_BASE):
        for pattern in ("lib/libmkl_rt.so*", "lib/libmkl_rt*.dylib", "Library/bin/mkl_rt*.dll"):
            found = sorted(glob.glob(os.path.join(base, pattern)), key=len)
            if found:
                return found[0]
    return None


#: Intel OpenMP's wait before an idle thread sleeps [ms], unless the user set ``KMP_BLOCKTIME``:
#: at its default (200 ms) PARDISO's threads spin on the other cores between solves and starve
#: the shell kernel's thread pool
BLOCKTIME_MS = "0"


def library():
    """``(pardiso, MKL_Set_Num_Threads, handle type)`` of the MKL runtime (loaded at the first
    call)."""
    global _lib
    if _lib is None:
        # read when the OpenMP runtime starts, at MKL's first parallel region (after this)
        os.environ.setdefault("KMP_BLOCKTIME", BLOCKTIME_MS)
        # pypardiso looks the library up at import (it makes a solver then): point it there first
        path = None if os.environ.get("PYPARDISO_MKL_RT") else mkl_runtime()
        if path is not None:
            os.environ["PYPARDISO_MKL_RT"] = path         # pypardiso's documented override
        try:
            import pypardiso                  # (loads mkl_rt, sets the function prototypes)
            probe = pypardiso.PyPardisoSolver()
        except OSError:
            if path is None:
                raise
            del os.environ["PYPARDISO_MKL_RT"]
            path = None                       # not loadable: pypardiso's own search
            import pypardiso
            probe = pypardiso.PyPardisoSolver()
        finally:
            if path is not None:
                del os.environ["PYPARDISO_MKL_RT"]
        _lib = (probe._mkl_pardiso, probe.libmkl.MKL_Set_Num_Threads, probe._pt_type)
    return _lib
