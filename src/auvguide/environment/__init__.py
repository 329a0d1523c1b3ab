"""Ocean currents and vertical disturbances, sampled on the simulation grid with a seeded generator."""
