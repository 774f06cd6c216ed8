"""numba, when it is installed: the compiled engines of the learners and of the exact solvers are optional."""

try:
    import numba
    from numba import prange
    AVAILABLE = True
except ImportError:  # pragma: no cover - exercised only where numba is missing
    numba = None
    prange = range
    AVAILABLE = False

__all__ = ["AVAILABLE", "numba", "prange"]
