"""Node plumbing shared by the suite: spin loop, diagnostics, sample-index checks."""

import difflib
import faulthandler
import math
import signal
import sys
import threading
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.impl.implementation_singleton import rclpy_implementation

RCLError = rclpy_implementation.RCLError

from motor_drive.core.errors import ConfigError

from motor_drive.nodes.dds import check_environment
from motor_drive.nodes.qos import STATUS

__all__ = ['Diagnostics', 'run', 'make_executor', 'publish_loop',
           'refuse_unknown_parameters', 'unknown_parameters']

OK, WARN, ERROR = DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR


class Diagnostics:
    """
    One DiagnosticStatus per node on /diagnostics (and the log), rate-limited.

    A new status is published at once. A repeat (a status already published within
    ``hold`` seconds, as when a fault and a warning alternate every sample) waits for the
    next ``period`` tick, which publishes the newest status; and no more than ``burst``
    statuses go out in any second. A flapping fault cannot flood /diagnostics or the log.
    ``tick`` also publishes every ``every`` samples, and a status not published for
    ``heartbeat`` seconds is published again (as diagnostic_updater does at 1 Hz): a reader
    that matched late, or missed the last change, still learns the state (a watcher that
    joined after a short run's "finished" waited for it forever).
    """

    def __init__(self, node, every: int, period: float = 0.5, hold: float = 5.0,
                 burst: int = 2, heartbeat: float = 1.0) -> None:
        self.node = node
        self.every = max(int(every), 1)
        self.hold, self.burst, self.heartbeat = hold, burst, heartbeat
        self._last_publish = -math.inf
        self.pub = node.create_publisher(DiagnosticArray, '/diagnostics', STATUS)
        self.level = OK
        self.message = 'starting'
        self.values: dict = {}
        self._count = 0
        self._emitted = {}            # (level, message) -> wall time it was last published
        self._recent = []             # wall times of the publishes in the last second
        self._pending = False
        self.suppressed = 0
        self.failed_publishes = 0
        self.slow_reader_waits = 0
        node.create_timer(period, self._flush, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def set(self, level: bytes, message: str, **values) -> None:
        """Set the status; published at once if new, at the next tick if a repeat."""
        self.values.update(values)
        if level == self.level and message == self.message:
            return
        self.level, self.message = level, message
        now = time.monotonic()
        repeat = now - self._emitted.get((level, message), -math.inf) < self.hold
        if repeat or not self._may_emit(now):
            self._pending = True
            self.suppressed += 1
            return
        self._emit(now)

    def _may_emit(self, now: float) -> bool:
        self._recent = [t for t in self._recent if now - t < 1.0]
        return len(self._recent) < self.burst

    def _flush(self) -> None:
        now = time.monotonic()
        if self._pending and self._may_emit(now):
            self._emit(now)
        elif now - self._last_publish >= self.heartbeat:
            self.publish()

    def _emit(self, now: float) -> None:
        if len(self._emitted) > 256:          # forget the old ones (k-numbered messages)
            self._emitted = {key: t for key, t in self._emitted.items()
                             if now - t < self.hold}
        self._emitted[(self.level, self.message)] = now
        self._recent.append(now)
        self._pending = False
        self.publish()
        log = self.node.get_logger()
        # rclpy ties a severity to each call site: one call per level
        if self.level == ERROR:
            log.error(self.message)
        elif self.level == WARN:
            log.warning(self.message)
        else:
            log.info(self.message)

    def tick(self, values=None) -> None:
        """
        Count a sample; publish every ``every`` samples.

        ``values`` is a callable returning the key/values to report, evaluated only when
        publishing (formatting every sample would cost the loop time).
        """
        self._count += 1
        if self._count % self.every == 0:
            if values is not None:
                self.values.update(values())
            self.publish()

    def publish(self) -> None:
        arr = DiagnosticArray()
        arr.header.stamp = self.node.get_clock().now().to_msg()
        st = DiagnosticStatus(level=self.level, name=self.node.get_fully_qualified_name(),
                              message=self.message, hardware_id='motor_drive')
        st.values = [KeyValue(key=k, value=str(v)) for k, v in self.values.items()]
        arr.status = [st]
        self._last_publish = time.monotonic()
        self.pub.publish(arr)


def publish_loop(pub, msg, diag: Diagnostics, patience: float = math.inf,
                 warn_after: float = 5.0) -> bool:
    """
    Publish a lock-step message; wait while a reader catches up; report, never crash.

    Fast DDS refuses a keep-all write when a reader lags so far behind that the writer's
    history is full (a starved recorder on a loaded machine). Lock-step keeps every
    sample (LOCKSTEP), so the write is retried until the reader has drained: the loop
    slows down to the reader's pace instead of losing a message. A wait longer than
    ``warn_after`` seconds is reported (WARN, then the previous status again). A finite
    ``patience`` (real-time mode, where the plant must not stall) gives up after that
    many seconds and counts a failed publish; the loop then heals itself: the inverter
    re-sends the sample it waits on, and every node answers a re-sent sample from its
    cache. A bag made in real-time mode can then miss a sample of a topic.
    """
    # waited on the wall clock: a refused write itself blocks (Fast DDS's max_blocking_time)
    delay, start, before = 0.001, time.monotonic(), None
    while True:
        try:
            pub.publish(msg)
            if before is not None:        # the reader caught up: the status it had
                diag.set(*before)
            return True
        except RCLError as exc:
            if 'cannot publish data' not in str(exc):
                return False          # e.g. the context shut down (Ctrl-C): no waiting
            waited = time.monotonic() - start
            if waited >= patience:
                diag.failed_publishes += 1
                diag.set(WARN, f'publish on {pub.topic_name} refused for {waited:.1f} s '
                         f'({str(exc).splitlines()[0]})', failed_publishes=diag.failed_publishes)
                return False
            if before is None and waited >= warn_after:
                before = (diag.level, diag.message)
                diag.slow_reader_waits += 1
                diag.set(WARN, f'publish on {pub.topic_name} waits for a slow reader '
                         f'(>{warn_after:.0f} s; lock-step drops nothing)',
                         slow_reader_waits=diag.slow_reader_waits)
        time.sleep(delay)
        delay = min(2 * delay, 0.1)


SHUTDOWN_GRACE = 10.0          # s a node may take to end once asked to, before it is cut short


def make_executor(context=None):
    """Return the events executor (about 2x faster here), or the default one on older rclpy."""
    try:
        from rclpy.experimental import EventsExecutor
        return EventsExecutor(context=context)
    except ImportError:
        from rclpy.executors import SingleThreadedExecutor
        return SingleThreadedExecutor(context=context)


def unknown_parameters(node) -> list:
    """Names given to ``node`` (params file, ``-p``) that it does not declare."""
    # rclpy keeps the overrides for this node (its own and the /** sections) here; Jazzy
    # and Kilted alike. A typo would otherwise be dropped without a word.
    overrides = getattr(node, '_parameter_overrides', {})
    return sorted(name for name in overrides if not node.has_parameter(name))


def refuse_unknown_parameters(node) -> None:
    """Raise ConfigError naming the node and every parameter it was given but lacks."""
    unknown = unknown_parameters(node)
    if not unknown:
        return
    known = list(node._parameters)
    hints = []
    for name in unknown:
        close = difflib.get_close_matches(name, known, n=1)
        hints.append(f'{name}' + (f' (did you mean {close[0]}?)' if close else ''))
    raise ConfigError(f'node {node.get_name()}: unknown parameter'
                      f'{"s" if len(unknown) > 1 else ""} {", ".join(hints)}')


def run(node_classes, args=None, executor_factory=make_executor) -> None:
    """
    Run one node, or several in one process, until shutdown (a spin_once loop:
    ROS_SETUP.md 'Known traps').

    A configuration error (an invalid value, or a parameter the node does not know) ends
    the process with exit code 2 and a message naming the parameter and the node, before
    anything is published. SIGINT is re-armed first: a node started as a background job of
    a non-interactive shell inherits it ignored, and Ctrl-C must still stop it. SIGUSR1
    prints every thread's Python stack to stderr (``kill -USR1 <pid>``: where a node hangs).
    """
    if not isinstance(node_classes, (list, tuple)):
        node_classes = (node_classes,)
    try:
        check_environment()
    except ConfigError as exc:
        print(f'{node_classes[0].__name__}: {exc}', file=sys.stderr)
        raise SystemExit(2)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    faulthandler.register(signal.SIGUSR1, all_threads=True)
    rclpy.init(args=args)
    threading.Thread(target=_end_once_shut_down, args=(rclpy.get_default_context(),),
                     name='shutdown watchdog', daemon=True).start()
    nodes, executor = [], None
    try:
        for cls in node_classes:
            try:
                nodes.append(cls())
                refuse_unknown_parameters(nodes[-1])
            except (ConfigError, ParameterException) as exc:
                print(f'{cls.__name__}: invalid configuration: {exc}', file=sys.stderr)
                raise SystemExit(2)
            except RCLError as exc:       # e.g. DDS security asked for but not available
                print(f'{cls.__name__}: cannot start: {exc}', file=sys.stderr)
                raise SystemExit(1)
        executor = executor_factory()
        for node in nodes:
            executor.add_node(node)
        while rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        _tear_down(executor, nodes)


def _end_once_shut_down(context, grace: float = SHUTDOWN_GRACE, poll: float = 0.5) -> None:
    """
    Watchdog thread: once ``context`` is shut down (rclpy's own SIGINT/SIGTERM handler does
    that in C, whatever the main thread is doing), the process has ``grace`` seconds to end;
    then every thread's stack goes to stderr and it exits with code 1. This covers a main
    thread that never sees its KeyboardInterrupt as well as a teardown that hangs.
    """
    while context.ok():
        time.sleep(poll)
    faulthandler.dump_traceback_later(grace, exit=True)


def _tear_down(executor, nodes, grace: float = SHUTDOWN_GRACE) -> None:
    """
    Stop the executor, then destroy the nodes and the context. A node asked to stop must
    stop: should the teardown hang (DDS under load), every thread's stack goes to stderr
    and the process exits with code 1 after ``grace`` seconds.
    """
    faulthandler.dump_traceback_later(grace, exit=True)
    if executor is not None:
        executor.shutdown()
    for node in nodes:
        node.destroy_node()
    rclpy.try_shutdown()
    faulthandler.cancel_dump_traceback_later()
