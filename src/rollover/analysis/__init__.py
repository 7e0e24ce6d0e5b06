"""Analyses over simulated runs: model comparison, switching error, (later) observability."""
