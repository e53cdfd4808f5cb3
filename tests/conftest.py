import os

os.environ.setdefault("NUMBA_CACHE_DIR", os.path.join(os.path.dirname(__file__), "..", ".numba_cache"))

from hypothesis import settings

# Kernels compile on first use, so the first example of a test may be slow: no deadline.
settings.register_profile("coopdyn", deadline=None, max_examples=60, derandomize=True)
settings.load_profile("coopdyn")
