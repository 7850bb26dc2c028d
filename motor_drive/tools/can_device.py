"""
motor_drive_can_device: the simulated sensorless drive of a scenario as a CiA 402 device on
a CAN bus, in a process of its own (the drive's firmware; no ROS). It answers SDO, NMT and
SYNC until SIGINT or SIGTERM.

    motor_drive_can_device z_sinusoid --interface slcan --channel /tmp/can/drive
"""

import argparse
import signal
import sys
import threading

import can
import canopen

from motor_drive.canbus.bus import BusConfig, open_network
from motor_drive.canbus.device import DriveDevice
from motor_drive.canbus.dictionary import drive_dictionary
from motor_drive.canbus.simulated_axis import IdealAxis, SimulatedAxis
from motor_drive.core.config import from_dict
from motor_drive.core.errors import ConfigError
from motor_drive.core.scenario import load_scenario, PROFILES
from motor_drive.tools.run_scenario import parse_overrides
from motor_drive.tools.scenarios import resolve_scenario, scenario_names

__all__ = ['main']


def serve(scenario: str, bus: BusConfig, node_id: int, overrides: dict,
          profile: str = 'exact', stop: threading.Event = None, ideal: bool = False) -> None:
    """Run the device until ``stop`` is set (or a signal ends the process)."""
    cfg = load_scenario(resolve_scenario(scenario), overrides, profile)
    axis = IdealAxis() if ideal else SimulatedAxis(cfg)
    network, close = open_network(bus)
    device = DriveDevice(network, node_id, axis, unit=cfg.motor.position_unit)
    stop = stop or threading.Event()
    what = 'an ideal axis (bus benchmark)' if ideal else f'{cfg.run.name}, {cfg.motor.name}'
    print(f'motor_drive_can_device: drive {node_id} ({what}) on '
          f'{bus.interface}:{bus.channel}', flush=True)
    try:
        while not stop.wait(0.5):
            pass
    finally:
        device.close()
        close()
        print(f'motor_drive_can_device: stopped after {device.cycles} cycles in '
              f'{device.sm.state.value}', flush=True)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog='motor_drive_can_device', description=__doc__.split(
        '\n\n')[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('scenario', nargs='?', default='z_sinusoid',
                    help=f'the drive behind the device: {scenario_names()}')
    ap.add_argument('--interface', default='slcan')
    ap.add_argument('--channel', help='serial port (pty) or channel name')
    ap.add_argument('--write-eds', metavar='FILE',
                    help="only write the drive's object dictionary as an EDS file and exit")
    ap.add_argument('--node-id', type=int, default=5)
    ap.add_argument('--log', default='', help='BLF file of the device\'s own traffic')
    ap.add_argument('--set', action='append', metavar='SECTION.KEY=VALUE')
    ap.add_argument('--profile', choices=PROFILES, default='exact')
    ap.add_argument('--ideal-axis', action='store_true',
                    help='no simulated drive: the position is the target at once (benchmark)')
    args = ap.parse_args(argv)
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    if args.write_eds:
        canopen.export_od(drive_dictionary(args.node_id), args.write_eds, doc_type='eds')
        print(f'motor_drive_can_device: wrote {args.write_eds} (node {args.node_id})')
        return 0
    if not args.channel:
        ap.error('--channel is required (or --write-eds)')
    try:
        bus = from_dict(BusConfig, {'interface': args.interface, 'channel': args.channel,
                                    'log': args.log}, prefix='bus.')
        if not 1 <= args.node_id <= 127:
            raise ConfigError(f'--node-id {args.node_id}: must be 1..127')
        serve(args.scenario, bus, args.node_id, parse_overrides(args.set), args.profile, stop,
              args.ideal_axis)
    except (ConfigError, can.CanError) as exc:      # a bad value; a bus that will not open
        print(f'motor_drive_can_device: {exc}', file=sys.stderr)
        return 2
    return 0


if __name__ == '__main__':
    sys.exit(main())
