"""The UDP side of the lockstep link (sitl.jsonlink contract)."""
