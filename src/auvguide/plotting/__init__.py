"""Figures from results. matplotlib is imported only inside this package."""
