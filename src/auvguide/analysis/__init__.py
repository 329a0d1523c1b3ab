"""Field and backseat log import and analysis."""
