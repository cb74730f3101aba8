"""sag: Search-Approach-Grasp on a quadruped manipulator with kinematically-decoupled impedance control."""

__version__ = "0.1.0"
