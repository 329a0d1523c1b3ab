"""Typed scenario configs (TOML), the versioned catalogue and the paper's experiments."""
