"""A robot's run as media: the MCAP log format, recording, reading a log back, the scene both draw, and the meshcat
replay (with its HTML/JS as package files)."""
