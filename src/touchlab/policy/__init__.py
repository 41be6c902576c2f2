"""Policies: predicted edge pose → next sensor move."""
