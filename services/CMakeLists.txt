# The daemon omegad and the client omegactl.
