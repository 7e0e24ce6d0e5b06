"""What every compiled or parallel piece stands on: the numba settings and cache fingerprint,
elementary functions, table interpolation, slot layouts, interrupts and the engine of many runs."""
