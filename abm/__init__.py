"""A SimPy discrete-event simulator of a foraging robot swarm that names its food sources."""

__version__ = "0.1.0"
