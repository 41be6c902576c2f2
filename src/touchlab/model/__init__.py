"""Edge-pose models: tactile image batch → (r mm, θ deg)."""
