"""navlearn: learning-based indoor robot navigation.

The classical stack (maps, A*, later DWA and the simulator) imports neither torch nor triggers
JIT compilation at import time; kernels compile (and are cached on disk) on first use.
"""

__version__ = "0.1.0"

from navlearn.cache import numba_cache_fallback

numba_cache_fallback()
