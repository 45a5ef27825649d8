"""Analyses of the controllers: operation counts, open-loop error, sweeps."""
