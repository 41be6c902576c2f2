"""One module per ``touchlab`` job; each exposes ``run(cfg)``."""
