"""Moved to `sitl.geometry` (issue #9: one geometry module). A re-export kept only while the
parallel branches of #9 merge; import from sitl.geometry, and delete this file once nothing
imports it (`grep -rn simbridge.frames`)."""
from sitl.geometry import quat_to_rot  # noqa: F401
