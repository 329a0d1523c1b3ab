"""Pure metric functions over simulation results."""
