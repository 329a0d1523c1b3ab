"""Autopilots: pitch PID, heading PID, integral SMC heading, LOS observer, propeller setting."""
