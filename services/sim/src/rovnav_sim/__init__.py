"""rovnav simulator: VideoRay Pro 3 plant, sensors, navigation module on SLCAN/TCP, ICB on
RS-232/TCP. The pure cores (plant, sensors, devices, world) do no I/O; ``live`` and ``main``
are the real-time shell."""
