"""simbridge's side of the airframe components: one module per kind, registered with
`@physics(kind)` in `PHYSICS` (simbridge/components/base.py has the interface). The model
builder composes the MJCF from every present kind's `mjcf`; the Simulator's one step loop calls
every kind's `begin_frame` once per frame and `substep` per physics substep and sums their
wrenches. Order = registration order here: hinges before the rotors (and later surfaces) they
carry, the body, then the arm (joints under the vehicle body). A new kind is one module imported here.
"""
from simbridge.components.base import PHYSICS, FrameInput, MjcfPart, PhysicsComponent, physics
from simbridge.components import hinges as _hinges     # noqa: F401  (registers "hinges")
from simbridge.components import rotors as _rotors     # noqa: F401  (registers "rotors")
from simbridge.components import body as _body         # noqa: F401  (registers "body")
from simbridge.components import arm as _arm           # noqa: F401  (registers "arm")

__all__ = ["PHYSICS", "FrameInput", "MjcfPart", "PhysicsComponent", "physics"]
