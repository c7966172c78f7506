"""khepera-emo: Gadanho & Hallam (2001), Robot Learning Driven by Emotions, in MuJoCo and dm_control."""

import os

# Headless unless told otherwise: dm_control otherwise tries GLFW at import and warns without a display.
# (Our replay draws with meshcat, not with MuJoCo's renderer; set MUJOCO_GL=egl to render with MuJoCo.)
os.environ.setdefault("MUJOCO_GL", "disable")
