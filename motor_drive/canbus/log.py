"""
CAN traffic to a BLF file beside the run's bag (python-can's writer; lossless, ROS_SETUP.md),
from a bus connection of its own, as a CAN analyser sees the bus: every frame, both ways.
"""

import pathlib

import can

__all__ = ['CanLog']


class CanLog:
    """Context manager: every frame on the bus (python-can ``bus_args``) goes to ``path``."""

    def __init__(self, path, **bus_args) -> None:
        self.path, self.bus_args = pathlib.Path(path), bus_args
        self.bus = self.notifier = self.writer = None

    def __enter__(self) -> 'CanLog':
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.bus = can.Bus(**self.bus_args)
        self.writer = can.BLFWriter(str(self.path))
        self.notifier = can.Notifier(self.bus, [self.writer])
        return self

    def __exit__(self, *_exc) -> None:
        self.notifier.stop()             # stops the writer too: the file is complete
        self.bus.shutdown()
