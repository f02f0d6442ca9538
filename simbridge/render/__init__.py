"""See the flight: the airframe's own MuJoCo model (simbridge.model_builder) with visual-only
looks per component kind (simbridge.render.looks), posed from a `.flight` log (video.py,
`sitl-render`) or from the live simulation (viewer.py, `sitl --viewer`). docs/render.md.

Nothing here is imported by the physics; importing this package does not import mujoco (the GL
backend, MUJOCO_GL, must be chosen first: simbridge.render.gl)."""
