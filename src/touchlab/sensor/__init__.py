"""Sensor backends: tactile images at the current pose."""
