"""ArmLab Station: a control station for the Interbotix RX200 arm with an overhead RealSense camera."""

__version__ = "0.1.0"
