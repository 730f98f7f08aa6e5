"""Readers and writers for what users own: parameter sets (TOML) now; .tir and CSV data later."""

from camber.symbolic.parameters import ParameterSet, load_parameter_set
from camber.codegen.files import atomic_write

__all__ = ["ParameterSet", "load_parameter_set", "atomic_write"]
