"""touchlab's Hydra sweeper plugin (``hydra/sweeper=touchlab``, the default of every touchlab job)."""
