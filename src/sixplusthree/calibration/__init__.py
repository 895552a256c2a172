"""Kinematic calibration of a built robot: per-leg geometry and encoder zeros from the jig of
Sec. X and from measured poses (simulate, identify, evaluate, plan). See docs/calibration.md."""
