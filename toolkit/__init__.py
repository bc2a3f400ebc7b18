"""Sliding mode trajectory tracking for URDF robot arms, on Pinocchio."""

__version__ = "0.1.0"
