"""Readers and writers for what users own: parameter sets (TOML), tyre property files (.tir) and
CSV tables with unit suffixes.  Everything is converted to SI on reading."""

from camber.codegen.files import atomic_write, write_csv
from camber.io.table import Table, read_table, write_table
from camber.io.tir import TirFile, parse_tir, read_tir
from camber.symbolic.parameters import ParameterSet, load_parameter_set

__all__ = ["ParameterSet", "load_parameter_set", "atomic_write", "write_csv", "TirFile", "read_tir", "parse_tir",
           "Table", "read_table", "write_table"]
