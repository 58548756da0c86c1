"""The receiver's palm, stated once: the simulator models it, the synthetic receiver and
the planners assume its size.

The simulated palm is a box (``RECEIVER_PALM_HALF_M``, half-extents in the hand's own
frame): x its half-length toward the object it touches, y its half-thickness (the palm
faces the object along y), z its half-height. The tracked hand point is the palm's centre, so a hand touches a surface
when its centre is half a palm's length in front of it.
"""

RECEIVER_PALM_HALF_M: tuple[float, float, float] = (0.045, 0.012, 0.06)
PALM_HALF_LENGTH_M = RECEIVER_PALM_HALF_M[0]
"""From the tracked hand point to the surface it touches the object with."""
PALM_HALF_THICKNESS_M = RECEIVER_PALM_HALF_M[1]
PALM_FACE_GAP_M = 0.007
"""How far short of pressing into a face a synthetic receiver's palm aims."""
