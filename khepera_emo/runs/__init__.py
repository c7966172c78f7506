"""Running the agent: the loop and its trials, statistics and periods, data-only checkpoints, experiments and sweeps,
the food-budget measurement, run directories and their provenance, `--set` overrides."""
