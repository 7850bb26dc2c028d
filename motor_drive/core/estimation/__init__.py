"""Sensor processing on the drive side: compensation of a sensor's systematic error."""
