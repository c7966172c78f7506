"""The arena: the world core and what it is built from (MJCF model, sensors, rays, the compiled step), and the
physics fidelity suite. It knows no minds: nothing here imports the agent, only the ground (config, seeding)."""
