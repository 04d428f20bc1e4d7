"""Reporting layer: tables and claims from stored runs, figures, playback, artifacts and the notebook runner."""
