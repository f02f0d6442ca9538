"""Moved to `sitl.geometry` (issue #9: one geometry module). A re-export kept only while the
parallel branches of #9 merge; import from sitl.geometry, and delete this file once nothing
imports it (`grep -rn estimation.quat`)."""
from sitl.geometry import (Quat, quat_angle_between, quat_conj,  # noqa: F401
                           quat_from_axis_angle, quat_mul, quat_normalize, rotate_ned_to_frd)
from sitl.geometry import quat_to_rot as rotation_tuple  # noqa: F401
