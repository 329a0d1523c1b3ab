"""Iver 3 backseat: NMEA codec (sans-IO), transport, driver with watchdog, simulated frontseat."""
