"""The simulator's front camera: a renderer of the seabed scene and an MJPEG-over-HTTP server.

Typical use from the simulator's main (``truth`` is whatever holds the true pose)::

    camera = CameraServer(lambda: {"x_m": truth.x_m, "y_m": truth.y_m, "z_m": truth.z_m,
                                   "roll_rad": truth.roll_rad, "pitch_rad": truth.pitch_rad,
                                   "yaw_rad": truth.yaw_rad},
                          host="127.0.0.1", port=7602, fps=25).start()
    ...
    camera.stop()
"""

from rovnav_sim.camera.render import CameraModel, CameraRenderer
from rovnav_sim.camera.scene import Scene
from rovnav_sim.camera.server import CameraServer

__all__ = ["CameraModel", "CameraRenderer", "CameraServer", "Scene"]
