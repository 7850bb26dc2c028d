"""Record the suite's topics to a bag while the node processes run; watch progress and health."""

import os
import signal
import struct
import sys
import threading
import time

from diagnostic_msgs.msg import DiagnosticArray
from motor_drive_msgs.msg import (DqCurrents, EstimatorState, Measurement, PlantTruth,
                                  StandstillResult, VoltageCommand)
import rclpy
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from std_srvs.srv import Trigger

from motor_drive.nodes.dds import check_environment
from motor_drive.nodes.qos import AUTHORITY_QOS, LOCKSTEP, RESULT_QOS, STATUS
from motor_drive.tools.bag import BagWriter, type_name

__all__ = ['record', 'TOPICS']

TOPICS = (
    ('/measurement', Measurement, LOCKSTEP), ('/plant_truth', PlantTruth, LOCKSTEP),
    ('/estimator_state', EstimatorState, LOCKSTEP), ('/voltage_command', VoltageCommand, LOCKSTEP),
    ('/dq_currents', DqCurrents, LOCKSTEP), ('/joint_states', JointState, STATUS),
    ('/diagnostics', DiagnosticArray, STATUS), ('/clock', Clock, STATUS),
    ('/standstill_result', StandstillResult, RESULT_QOS),
    ('/command_authority', String, AUTHORITY_QOS),
)


def sample_index(cdr: bytes) -> int:
    """
    Return field ``k`` of a serialized message that starts ``std_msgs/Header header; uint64 k``.

    Reads the CDR bytes directly (encapsulation, stamp, frame_id, aligned uint64): the
    recorder must keep up with the loop without deserialising every message.
    """
    endian = '<' if cdr[1] & 1 else '>'
    (n,) = struct.unpack_from(endian + 'I', cdr, 12)
    pos = 16 + n
    pos += (-(pos - 4)) % 8
    return struct.unpack_from(endian + 'Q', cdr, pos)[0]


def finished_at(cdr: bytes):
    """Return the last sample index if this /diagnostics says inverter_sim finished, else None."""
    for st in deserialize_message(cdr, DiagnosticArray).status:
        if st.name.endswith('inverter_sim') and st.message.startswith('finished'):
            values = {kv.key: kv.value for kv in st.values}
            return int(values['k']) - 1
    return None


def _on_sigterm(_signum, _frame):
    raise KeyboardInterrupt


class BackgroundSpin:
    """
    Spin an executor in its own thread at a lower priority until stopped.

    The loop is latency-bound on 2 cores: the nodes run first and the recorder's keep-all
    queues let it catch up while the loop waits (nothing is dropped). Linux niceness is per
    thread, so the caller's priority, and that of the processes it starts later (the next
    run of a test session), stay as they were.
    """

    def __init__(self, executor, niceness: int = 10) -> None:
        self.error = None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, args=(executor, niceness),
                                        name='recorder-spin', daemon=True)
        self._thread.start()

    def _run(self, executor, niceness: int) -> None:
        os.nice(niceness)
        try:
            while not self._stop.is_set():
                executor.spin_once(timeout_sec=0.05)
        except BaseException as exc:   # re-raised by wait() in the caller's thread
            self.error = exc

    def wait(self, seconds: float) -> None:
        """Sleep in the caller's thread (signals arrive there); raise what the spin raised."""
        if self.error is not None:
            raise self.error
        time.sleep(seconds)

    def stop(self) -> None:
        self._stop.set()
        self._thread.join()


def spin_until(executor, done, timeout: float) -> bool:
    """Spin ``executor`` until ``done()`` or ``timeout`` seconds; return done()."""
    deadline = time.monotonic() + timeout
    while not done() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    return done()


def record(bag_path, n_samples: int, start_processes, progress: bool = True,
           timeout: float = None, prepare=None, stall_timeout: float = 120.0) -> dict:
    """
    Subscribe to every topic, start the nodes, record until the inverter has finished and
    its last command arrived (n samples of the scenario plus those of the start-up).

    The nodes come up with inverter_sim waiting; its ``~/start`` is called once every loop
    topic's publisher is matched to the recorder, so the bag misses no sample.
    ``prepare(node, wait)`` runs just before that (the start-up sequence); it returns
    (ok, reason, info) and a refusal ends the run before the drive enables.

    Returns {'completed', 'reason', 'samples_per_s', 'messages'}. The bag is closed in
    every case (end of run, dead node, timeout, Ctrl-C), so what was recorded stays readable.

    ``start_processes()`` returns the running nodes: ``dead()`` gives (name, returncode,
    the ROS node names it hosted) of one that exited, or None; ``stop()`` ends them all.

    ``stall_timeout``: wall seconds without a new sample before the run is stopped as
    stalled (progress, not a total: a loaded machine runs slower, never wrongly).
    ``timeout``: an optional limit on the whole run.
    """
    # SIGTERM and SIGINT end the recording cleanly; SIGINT is re-armed because a private
    # rclpy context installs no handler and it may have been inherited ignored
    previous = signal.signal(signal.SIGTERM, _on_sigterm)
    previous_int = signal.signal(signal.SIGINT, signal.default_int_handler)
    check_environment()
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node('motor_drive_recorder', context=context)
    writer = BagWriter(bag_path)
    state = {'k': -1, 't_first': None, 'end_k': None}
    last_k = {topic: -1 for topic, _cls, qos in TOPICS if qos is LOCKSTEP}

    def make_cb(topic):
        def cb(data):
            writer.write(topic, time.time_ns(), data)
            if topic in last_k:
                last_k[topic] = sample_index(data)
            if topic == '/voltage_command':
                state['k'] = last_k[topic]
            elif topic == '/measurement' and state['t_first'] is None:
                state['t_first'] = time.monotonic()
            elif topic == '/diagnostics' and state['end_k'] is None:
                state['end_k'] = finished_at(data)
        return cb

    loop_subs = []
    for topic, cls, qos in TOPICS:
        writer.add_topic(topic, type_name(cls))
        sub = node.create_subscription(cls, topic, make_cb(topic), qos, raw=True)
        if qos is LOCKSTEP:
            loop_subs.append(sub)
    start = node.create_client(Trigger, '/inverter_sim/start')
    start_future = None
    info = {}
    executor = rclpy.executors.SingleThreadedExecutor(context=context)
    executor.add_node(node)
    procs = None
    completed, reason, gone = False, '', ()
    t_start = t_progress = time.monotonic()
    seen_k = -1
    t_print = 0.0
    spinner = None
    try:
        procs = start_processes()
        while True:
            if spinner is None:
                executor.spin_once(timeout_sec=0.05)
            else:
                spinner.wait(0.05)
            now = time.monotonic()
            # start the run only once every loop topic's publisher is matched to the recorder
            if (start_future is None and start.service_is_ready()
                    and all(s.get_publisher_count() >= 1 for s in loop_subs)):
                if prepare is not None:
                    ok, why, info['startup'] = prepare(
                        node, lambda done, t: spin_until(executor, done, t))
                    if not ok:
                        reason = why
                        break
                start_future = start.call_async(Trigger.Request())
                spinner = BackgroundSpin(executor)
            failed = (info.get('startup') or {}).get('failed')
            if failed:                    # a start-up that runs in the loop was refused
                reason = failed
                break
            if state['end_k'] is not None and state['k'] >= state['end_k']:
                completed, reason = True, 'finished'
                break
            dead = procs.dead()
            if dead:
                name, code, gone = dead
                reason = f'node {name} exited with code {code} at sample {state["k"] + 1}'
                break
            if state['k'] != seen_k or start_future is None:
                seen_k, t_progress = state['k'], now
            if now - t_progress > stall_timeout:
                reason = (f'stalled: no new sample for {stall_timeout:.0f} s at sample '
                          f'{state["k"] + 1}')
                break
            if timeout is not None and now - t_start > timeout:
                reason = f'timeout after {timeout:.0f} s at sample {state["k"] + 1}'
                break
            if progress and now - t_print > 1.0:
                t_print = now
                rate = _rate(state, now)
                k = state['k'] + 1
                done = (f'{100.0 * k / n_samples:5.1f} %' if k <= n_samples
                        else 'with the start-up\'s samples')
                print(f'\r  sample {k}/{n_samples} ({done}), {rate:6.0f} samples/s',
                      end='', file=sys.stderr, flush=True)
        # drain what is still queued for the recorder: a starved recorder can be thousands
        # of messages behind (keep-all); bounded by progress, as the run is
        rate = _rate(state, time.monotonic())
        target, seen, t_moved = state['k'], dict(last_k), time.monotonic()
        spinner = spinner or BackgroundSpin(executor)
        waiting = live_topics(node, last_k, gone)
        while (any(last_k[t] < target for t in waiting)
               and time.monotonic() - t_moved < stall_timeout):
            spinner.wait(0.05)
            if last_k != seen:
                seen, t_moved = dict(last_k), time.monotonic()
        spinner.wait(0.1)
    except KeyboardInterrupt:
        reason = f'interrupted at sample {state["k"] + 1}'
        rate = _rate(state, time.monotonic())
    finally:
        if spinner is not None:
            spinner.stop()
        writer.close()
        # leave the graph before the nodes do. A participant that sees remote endpoints go
        # while it destroys its own can deadlock in Fast DDS 3.2 (eProsima/Fast-DDS#6502):
        # the receive thread holds the PDP mutex and waits for the event thread, which waits
        # for that mutex. Seen once: the recorder hung in destroy_node while the nodes shut
        # down. The nodes are stopped after, with SIGKILL behind their grace.
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)
        if procs is not None:
            procs.stop()
        signal.signal(signal.SIGTERM, previous)
        signal.signal(signal.SIGINT, previous_int)
        if progress:
            print(file=sys.stderr)
    return {'completed': completed, 'reason': reason, 'samples_per_s': rate,
            'messages': writer.count, **info}


def live_topics(node, topics, gone) -> list:
    """
    Return the ``topics`` that a node not named in ``gone`` publishes (all of them when
    none is gone: a run that ended waits for every sample, from whichever writer).

    What a killed node sent and the recorder has not acknowledged is gone with its writer's
    history (reliable, keep-all): waiting for it would only run into the stall timeout.
    """
    if not gone:
        return list(topics)
    return [t for t in topics
            if any(i.node_name not in gone for i in node.get_publishers_info_by_topic(t))]


def _rate(state, now) -> float:
    """Samples per wall second since the first measurement arrived."""
    if state['t_first'] is None or now <= state['t_first']:
        return 0.0
    return (state['k'] + 1) / (now - state['t_first'])
