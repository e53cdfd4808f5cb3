from hypothesis import settings

# Kernels compile on first use, so the first example of a test may be slow: no deadline.
settings.register_profile("coopdyn", deadline=None, max_examples=60, derandomize=True)
settings.load_profile("coopdyn")
