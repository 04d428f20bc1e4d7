"""Experiments layer: the typed configuration, the on-disk store, grids of runs and their executors."""
