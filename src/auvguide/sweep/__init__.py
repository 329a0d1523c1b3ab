"""Monte-Carlo and parameter sweeps: local process pool by default, Dask cluster on request."""
