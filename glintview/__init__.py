"""glintview: real-time procedural multiscale glints (Zirr & Kaplanyan, i3D 2016)."""

__version__ = "0.1.0"
