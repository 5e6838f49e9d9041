"""numba kernels of the chips engine: plain arrays in, plain arrays out (no Python objects)."""
