"""The one place where numba JIT options are set for every kernel of the package."""

from collections.abc import Callable
from typing import Any, TypeVar

from numba import njit

F = TypeVar("F", bound=Callable[..., Any])

#: Options for every kernel: compiled lazily on first call, cached on disk, no Python fallback.
JIT_OPTIONS: dict[str, Any] = {
    "cache": True,
    "nogil": True,
    "fastmath": False,
    "boundscheck": False,
    "error_model": "numpy",
}


def kernel(func: F) -> F:
    """Decorate a hot loop as a numba kernel with the project's options."""
    return njit(**JIT_OPTIONS)(func)


def finite_kernel(func: F) -> F:
    """A kernel whose inputs and intermediates are always finite: fastmath lets LLVM vectorise
    its reductions (reassociation is then allowed; results may differ in the last bits)."""
    return njit(**{**JIT_OPTIONS, "fastmath": True})(func)


def inline_kernel(func: F) -> F:
    """A small helper inlined into the kernels that call it (numba IR-level inlining)."""
    return njit(inline="always", **JIT_OPTIONS)(func)
