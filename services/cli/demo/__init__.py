"""``handover demo``: the command (``command``) and the local cell it starts (``cell``)."""
