"""Integrators, the multi-rate closed loop and the SimulationResult."""
