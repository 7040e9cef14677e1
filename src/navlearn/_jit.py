"""The one place where numba JIT options are set for every kernel of the package."""

from numba import njit

#: Options for every kernel: compiled lazily on first call, cached on disk, no Python fallback.
JIT_OPTIONS = {"cache": True, "nogil": True, "fastmath": False, "boundscheck": False}


def kernel(func):  # type: ignore[no-untyped-def]
    """Decorate a hot loop as a numba kernel with the project's options."""
    return njit(**JIT_OPTIONS)(func)


def inline_kernel(func):  # type: ignore[no-untyped-def]
    """A small helper inlined into the kernels that call it (numba IR-level inlining)."""
    return njit(inline="always", **JIT_OPTIONS)(func)
