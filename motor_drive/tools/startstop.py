"""
motor_drive_startstop: start and stop the graph the ways a ROS user does, and count.

Three trials, each repeated ``--runs`` times on its own ROS domain:

- ``launch``: the four nodes started as ``ros2 launch motor_drive sensorless_linear.launch.py``
  starts them (launch is not on PyPI): the executable ``ros2 run`` finds
  (``<prefix>/lib/motor_drive/<node>``), ``-r __node:=<node>``, the shipped params file, and
  ``use_sim_time`` in a params file of its own, as launch_ros writes a parameter dict.
  Success: the drive starts by itself and the inverter reports ``finished``.
- ``shell``: the same four executables started by hand from a non-interactive shell as
  background jobs (they inherit SIGINT ignored), then each stopped with SIGINT.
- ``ctrl-c``: ``motor_drive_suite`` interrupted with SIGINT, once started directly and once
  as a background job of a non-interactive shell (SIGINT inherited ignored). Success: it
  exits, no node process outlives it, and the bag opens with a standard reader.

Prints a line per trial, the tally and the stop times (median, worst).
"""

import argparse
import os
import pathlib
import signal
import statistics
import subprocess
import sys
import tempfile
import time

import yaml

from motor_drive.nodes.dds import check_environment
from motor_drive.nodes.graph import LAUNCH_NODES, uses_sim_time
from motor_drive.tools.processes import domain_id_arg, ros_environment, stop

__all__ = ['executable', 'launch_arguments', 'Watcher', 'trial_launch', 'trial_shell',
           'trial_ctrl_c', 'children', 'wait_gone', 'main']

SHIPPED_PARAMS = pathlib.Path(__file__).resolve().parents[2] / 'config' / 'nodes' / \
    'sensorless_linear.yaml'


def executable(name: str) -> str:
    """The file ``ros2 run motor_drive <name>`` executes (ament index prefix, lib/motor_drive)."""
    from ament_index_python.packages import get_package_prefix
    os.environ.setdefault('AMENT_PREFIX_PATH', sys.prefix)
    return str(pathlib.Path(get_package_prefix('motor_drive')) / 'lib' / 'motor_drive' / name)


def launch_arguments(name: str, params: pathlib.Path, scratch: pathlib.Path,
                     extra=()) -> list:
    """The command line launch_ros gives node ``name`` of launch/sensorless_linear.launch.py."""
    own = scratch / f'launch_params_{name}.yaml'     # launch_ros writes dicts to a file
    own.write_text(yaml.safe_dump({'/**': {'ros__parameters': {
        'use_sim_time': uses_sim_time(name)}}}))
    return [executable(name), '--ros-args', '-r', f'__node:={name}', '--params-file',
            str(params), '--params-file', str(own), *extra]


class Watcher:
    """A node on the trial's domain that reads the drive's diagnostics and results."""

    def __init__(self, domain_id: int) -> None:
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from motor_drive_msgs.msg import StandstillResult
        from motor_drive.nodes.qos import RESULT_QOS, STATUS
        check_environment()
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node('motor_drive_startstop', context=self.context)
        self.executor = rclpy.executors.SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.status = {}          # node name -> list of (level, message)
        self.results = []
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self._on_diag, STATUS)
        self.node.create_subscription(StandstillResult, '/standstill_result',
                                      self.results.append, RESULT_QOS)

    def _on_diag(self, msg) -> None:
        for st in msg.status:
            self.status.setdefault(st.name.lstrip('/'), []).append((st.level, st.message))

    def finished(self) -> bool:
        return any(m.startswith('finished') for _l, m in self.status.get('inverter_sim', ()))

    def errors(self) -> list:
        from diagnostic_msgs.msg import DiagnosticStatus
        return [f'{n}: {m}' for n, seen in self.status.items() for level, m in seen
                if level == DiagnosticStatus.ERROR]

    def spin_until(self, done, timeout: float) -> bool:
        deadline = time.monotonic() + timeout
        while not done() and time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.1)
        return done()

    def close(self) -> None:
        import rclpy
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def _until_finished(watcher, procs, timeout: float) -> str:
    """'' once the inverter finished without an ERROR anywhere; else what went wrong."""
    ok = watcher.spin_until(lambda: watcher.finished() or watcher.errors()
                            or any(p.poll() is not None for p in procs), timeout)
    if watcher.errors():
        return '; '.join(watcher.errors()[:3])
    dead = [p.args[0] for p in procs if p.poll() is not None]
    if dead:
        return f'exited: {dead}'
    return '' if ok else f'not finished within {timeout:.0f} s'


def trial_launch(domain_id: int, scratch: pathlib.Path, extra=('-p', 'run.duration:=0.02'),
                 timeout: float = 900.0, params: pathlib.Path = SHIPPED_PARAMS) -> dict:
    """The four nodes as the launch file starts them (plus ``extra`` arguments, e.g. a
    shorter run), with the shipped params file or ``params``; the drive must start by
    itself."""
    watcher = Watcher(domain_id)
    env = ros_environment(domain_id)
    procs = [subprocess.Popen(launch_arguments(name, params, scratch, extra),
                              env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                              start_new_session=True) for name in LAUNCH_NODES]
    t0 = time.monotonic()
    try:
        why = _until_finished(watcher, procs, timeout)
        if not why and not watcher.results:
            # a watcher that matched late learns "finished" from the 1 s status heartbeat;
            # the latched standstill_result follows once its writer is discovered (seconds)
            watcher.spin_until(lambda: bool(watcher.results), 60.0)
        from motor_drive_msgs.msg import StandstillResult
        detected = bool(watcher.results) and \
            watcher.results[-1].status == StandstillResult.STATUS_SUCCEEDED
        return {'ok': not why, 'why': why, 'seconds': time.monotonic() - t0,
                'detected': detected}
    finally:
        watcher.close()
        stop(procs)


def children(pid: int) -> list:
    """PIDs of the child processes of ``pid``."""
    out = subprocess.run(['pgrep', '-P', str(pid)], capture_output=True, text=True).stdout
    return [int(p) for p in out.split()]


def wait_gone(pids, timeout: float) -> list:
    """Wait until the processes ``pids`` have exited; return those still alive."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        alive = [p for p in pids if _alive(p)]
        if not alive:
            return []
        time.sleep(0.05)
    return [p for p in pids if _alive(p)]


def _alive(pid: int) -> bool:
    try:
        with open(f'/proc/{pid}/stat') as f:
            return f.read().split()[2] != 'Z'
    except OSError:
        return False


def trial_shell(domain_id: int, scratch: pathlib.Path, run=None, timeout: float = 900.0) -> dict:
    """Hand start from a non-interactive shell (background jobs), then SIGINT to each node.
    Each node's stderr goes to ``scratch/<node>.log``; a node that outlives its SIGINT is
    named, with the Python stack it printed on SIGUSR1."""
    params = scratch / 'params.yaml'              # the shipped file, ``run`` values changed
    data = yaml.safe_load(SHIPPED_PARAMS.read_text())
    data['/**']['ros__parameters']['run'].update(run or {'duration': 0.02})
    params.write_text(yaml.safe_dump(data))
    jobs = ' '.join(f'"{executable(n)}" --ros-args --params-file "{params}" '
                    f'2> "{scratch / n}.log" &' for n in LAUNCH_NODES)
    shell = subprocess.Popen(['bash', '-c', f'{jobs} wait'], env=ros_environment(domain_id),
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                             start_new_session=True)
    watcher = Watcher(domain_id)
    t0 = time.monotonic()
    try:
        why = _until_finished(watcher, [shell], timeout)
        seconds = time.monotonic() - t0
        pids = children(shell.pid)                  # the background jobs
        if len(pids) != len(LAUNCH_NODES) and not why:
            why = f'{len(pids)} node processes found, not {len(LAUNCH_NODES)}'
        for pid in pids:
            os.kill(pid, signal.SIGINT)
        t_stop = time.monotonic()
        left = wait_gone(pids, 30.0)
        if left and not why:
            why = f'{len(left)} node(s) ignored SIGINT: ' + _stuck(left, scratch)
        # nodes that hung after SIGINT and were ended by their watchdog (nodes.common.run)
        cut = [n for n in LAUNCH_NODES if 'Timeout (' in _log(scratch, n)]
        return {'ok': not why, 'why': why, 'seconds': seconds,
                'stop_s': time.monotonic() - t_stop, 'cut_short': cut}
    finally:
        watcher.close()
        stop([shell])


def _stuck(pids, scratch: pathlib.Path) -> str:
    """Name each stuck node and append the stacks it prints on SIGUSR1 (nodes.common.run)."""
    names = []
    for pid in pids:
        name = next((pathlib.Path(a).name for a in _cmdline(pid)
                     if pathlib.Path(a).name in LAUNCH_NODES), '?')
        names.append(f'{name} (pid {pid})')
        os.kill(pid, signal.SIGUSR1)
    time.sleep(1.0)                                 # faulthandler writes at once
    logs = [f'--- {n}.log ---\n' + _log(scratch, n)[-4000:] for n in LAUNCH_NODES]
    return ', '.join(names) + '\n' + '\n'.join(logs)


def _log(scratch: pathlib.Path, node: str) -> str:
    """What node ``node`` wrote to stderr in the shell trial ('' before it started)."""
    path = scratch / f'{node}.log'
    return path.read_text() if path.exists() else ''


def _cmdline(pid: int) -> list:
    try:
        with open(f'/proc/{pid}/cmdline', 'rb') as f:
            return [a.decode() for a in f.read().split(b'\0') if a] or ['?']
    except OSError:
        return ['?']


def trial_ctrl_c(domain_id: int, scratch: pathlib.Path, inherited_ignored: bool,
                 after_samples: int = 2000) -> dict:
    """SIGINT to a running motor_drive_suite; it must stop, leave no node, keep the bag."""
    from rosbags.rosbag2 import Reader
    out = scratch / 'run'
    suite = [executable('motor_drive_suite'), 'l_e2', '--out', str(out), '--domain-id',
             str(domain_id), '--duration', '20', '--no-plot']
    cmd = (['bash', '-c', ' '.join(f'"{a}"' for a in suite) + ' & wait'] if inherited_ignored
           else suite)
    proc = subprocess.Popen(cmd, env=ros_environment(domain_id), stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        if not _recording(out, after_samples, proc):
            return {'ok': False, 'why': 'the suite never recorded samples'}
        target = children(proc.pid)[0] if inherited_ignored else proc.pid
        nodes = children(target)
        os.kill(target, signal.SIGINT)
        t0 = time.monotonic()
        stuck = wait_gone([target], 60.0)
        stop_s = time.monotonic() - t0
        orphans = wait_gone(nodes, 5.0)
        why = ('the suite ignored SIGINT' if stuck else
               f'{len(orphans)} node(s) outlived the suite' if orphans else '')
        try:
            with Reader(out / 'bag') as reader:
                messages = reader.message_count
        except Exception as exc:          # noqa: BLE001 - reported as the trial's failure
            messages, why = 0, why or f'bag unreadable: {exc}'
        return {'ok': not why, 'why': why, 'stop_s': stop_s, 'messages': messages}
    finally:
        stop([proc])


def _recording(out: pathlib.Path, samples: int, proc, timeout: float = 120.0) -> bool:
    """Wait until the suite's bag holds some loop samples (about 1 kB each)."""
    mcap = out / 'bag' / 'bag.mcap'
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and proc.poll() is None:
        if mcap.exists() and mcap.stat().st_size > 1000 * samples:
            return True
        time.sleep(0.1)
    return False


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--runs', type=int, default=20, help='repetitions of each trial')
    ap.add_argument('--trials', nargs='+', default=['launch', 'shell', 'ctrl-c'],
                    choices=['launch', 'shell', 'ctrl-c'])
    ap.add_argument('--domain-id', type=domain_id_arg, default=90, help='first ROS_DOMAIN_ID used')
    args = ap.parse_args(argv)
    kinds = {'launch': [lambda d, s: trial_launch(d, s)],
             'shell': [lambda d, s: trial_shell(d, s)],
             'ctrl-c': [lambda d, s: trial_ctrl_c(d, s, False),
                        lambda d, s: trial_ctrl_c(d, s, True)]}
    labels = {'launch': ['launch file arguments'], 'shell': ['hand start from a shell'],
              'ctrl-c': ['Ctrl-C, SIGINT as is', 'Ctrl-C, SIGINT inherited ignored']}
    failed = 0
    for kind in args.trials:
        for trial, label in zip(kinds[kind], labels[kind]):
            results = []
            for i in range(args.runs):
                with tempfile.TemporaryDirectory(prefix='motor_drive_startstop_') as scratch:
                    r = trial(args.domain_id + i % 10, pathlib.Path(scratch))
                results.append(r)
                print(f'  {label} {i + 1}/{args.runs}: {"ok" if r["ok"] else "FAILED"}'
                      f'{" " + r["why"] if r.get("why") else ""}', file=sys.stderr, flush=True)
            ok = sum(r['ok'] for r in results)
            failed += len(results) - ok
            line = f'{label}: {ok} of {len(results)}'
            for key, what in (('seconds', 'to finish'), ('stop_s', 'to stop')):
                values = [r[key] for r in results if key in r]
                if values:
                    line += (f'; {what} median {statistics.median(values):.2f} s, '
                             f'worst {max(values):.2f} s')
            cut = sum(bool(r.get('cut_short')) for r in results)
            if cut:
                line += f'; {cut} ended by the shutdown watchdog (a node hung after SIGINT)'
            print(line, flush=True)
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())
