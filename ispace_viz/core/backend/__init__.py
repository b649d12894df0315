"""Compiled kernels (numba) and the thread pool behind them: ``kernels`` decides numpy or compiled
per call size (one dispatcher), ``parallel`` splits work over the cores."""
