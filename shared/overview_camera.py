"""The one view of the whole cell, stated once: the simulator's ``overview`` camera (its
videos) and the web viewer's starting camera.

It stands off to the side of the handover zone and a little in front of it, so it sees
both arms and the whole person. World frame [m]: z up, x from the robot toward the
receiver.
"""

OVERVIEW_CAMERA_POS_M: tuple[float, float, float] = (1.3, -2.6, 1.45)
OVERVIEW_CAMERA_TARGET_M: tuple[float, float, float] = (0.45, 0.0, 0.9)
