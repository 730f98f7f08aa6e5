"""Bundled data: parameter sets (params/*.toml), and later tyre files and test data."""
