"""Bundled data: parameter sets (params/*.toml, params/tyres/*.toml) and public .tir files (tires/, with licences)."""
