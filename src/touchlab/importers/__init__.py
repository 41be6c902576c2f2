"""Importers: datasets recorded by other tactile tool chains, converted to touchlab HDF5 files."""
