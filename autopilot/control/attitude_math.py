"""Moved to `sitl.geometry` (issue #9: one geometry module). A re-export kept only while the
parallel branches of #9 merge; import from sitl.geometry, and delete this file once nothing
imports it (`grep -rn attitude_math`)."""
from sitl.geometry import (euler_rates, euler_to_quat, quat_to_euler,  # noqa: F401
                           rotate_frd_to_ned, wrap_pi)
