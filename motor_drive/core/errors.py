"""Errors raised by the core; each message names the thing that is wrong."""


class ConfigError(ValueError):
    """A configuration value is missing, malformed, out of range or inconsistent."""


class DimensionError(ValueError):
    """An array has the wrong shape."""


class FaultError(RuntimeError):
    """The drive detected a fault and put its output in the safe state."""
