"""The looks of the component kinds (base.py has the interface); one module per kind."""
from simbridge.render.looks.base import LOOKS, Look, PoseSample, look
from simbridge.render.looks import body as _body        # noqa: F401  (registers "body")
from simbridge.render.looks import hinges as _hinges    # noqa: F401  (registers "hinges")
from simbridge.render.looks import rotors as _rotors    # noqa: F401  (registers "rotors")
from simbridge.render.looks import arm as _arm          # noqa: F401  (registers "arm")
from simbridge.render.looks import surfaces as _surfaces  # noqa: F401  (registers "surfaces")

__all__ = ["LOOKS", "Look", "PoseSample", "look"]
