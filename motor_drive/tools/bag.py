"""
rosbag2 (MCAP, metadata version 9) recording and read-back with the ``rosbags`` library.

Message definitions are embedded (custom ones from msg_defs/), so any rosbag2 reader
(``ros2 bag info``, rosbags, the mcap tools) can decode the bag.
"""

import pathlib

import numpy as np
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.typesys import get_types_from_msg, get_typestore, Stores

from motor_drive.core.trace import Trace

__all__ = ['typestore', 'type_name', 'BagWriter', 'read_trace', 'read_diagnostics', 'MSG_DIRS']


def _msg_dirs() -> list:
    src = pathlib.Path(__file__).resolve().parents[2] / 'msg_defs' / 'msg'
    dirs = [src] if src.is_dir() else []
    try:
        from ament_index_python.packages import get_package_share_directory
        dirs.append(pathlib.Path(get_package_share_directory('motor_drive_msgs')) / 'msg')
    except Exception:   # noqa: BLE001 - no ament index: the source tree is enough
        pass
    return dirs


MSG_DIRS = _msg_dirs()


def typestore():
    """Return a Kilted typestore with motor_drive_msgs registered from its .msg files."""
    ts = get_typestore(Stores.ROS2_KILTED)
    for d in MSG_DIRS:
        types = {}
        for f in sorted(d.glob('*.msg')):
            types.update(get_types_from_msg(f.read_text(), f'motor_drive_msgs/msg/{f.stem}'))
        if types:
            ts.register(types)
            return ts
    raise FileNotFoundError('motor_drive_msgs .msg files not found (msg_defs/msg)')


def type_name(cls) -> str:
    """The rosbag2 type name of a generated message class (``sensor_msgs/msg/JointState``)."""
    return f'{cls.__module__.split(".")[0]}/msg/{cls.__name__}'


class BagWriter:
    """Append serialized (CDR) messages to a new MCAP bag directory."""

    def __init__(self, path) -> None:
        self.ts = typestore()
        self.writer = Writer(pathlib.Path(path), version=9, storage_plugin=StoragePlugin.MCAP)
        self.writer.open()
        self.connections = {}
        self.count = 0

    def add_topic(self, topic: str, msgtype: str) -> None:
        if topic not in self.connections:
            self.connections[topic] = self.writer.add_connection(topic, msgtype,
                                                                 typestore=self.ts)

    def write(self, topic: str, t_ns: int, data: bytes) -> None:
        self.writer.write(self.connections[topic], t_ns, data)
        self.count += 1

    def close(self) -> None:
        self.writer.close()


TOPIC_TYPES = {
    'measurement': 'motor_drive_msgs/msg/Measurement',
    'plant_truth': 'motor_drive_msgs/msg/PlantTruth',
    'estimator_state': 'motor_drive_msgs/msg/EstimatorState',
    'voltage_command': 'motor_drive_msgs/msg/VoltageCommand',
    'dq_currents': 'motor_drive_msgs/msg/DqCurrents',
}


def read_trace(path, namespace: str = '') -> Trace:
    """Rebuild the run's Trace from a bag (scenario samples present on every loop topic)."""
    ts = typestore()
    by_topic = {name: {} for name in TOPIC_TYPES}
    prefix = namespace.rstrip('/') + '/' if namespace else '/'
    with Reader(pathlib.Path(path)) as reader:
        conns = [c for c in reader.connections if c.topic[len(prefix):] in TOPIC_TYPES]
        for conn, _t, raw in reader.messages(connections=conns):
            msg = ts.deserialize_cdr(raw, conn.msgtype)
            by_topic[conn.topic[len(prefix):]][int(msg.k)] = msg
    ks = sorted(set.intersection(*(set(v) for v in by_topic.values())))
    # the start-up's samples (DC alignment, homing) are not the scenario's: counted, as in
    # run_in_process (the detector's commands have no estimate: count the commands)
    commands = by_topic['voltage_command']
    ks = [k for k in ks if not commands[k].start_up]
    trace = Trace(len(ks))
    trace.start_up_samples = sum(1 for c in commands.values() if c.start_up)
    d = trace.data
    for i, k in enumerate(ks):
        m, tr = by_topic['measurement'][k], by_topic['plant_truth'][k]
        e, c, dq = (by_topic['estimator_state'][k], by_topic['voltage_command'][k],
                    by_topic['dq_currents'][k])
        d['t'][i] = m.t
        d['i_abc_meas'][i, :len(m.i_abc)] = m.i_abc
        d['encoder'][i] = m.encoder_position
        d['mrps'][i] = m.mrps_angle
        d['u_ab'][i] = m.u_ab
        d['x_true'][i], d['v_true'][i], d['theta_true'][i] = tr.position, tr.velocity, tr.theta_e
        d['i_ab_true'][i] = tr.i_ab
        d['load_true'][i] = tr.load_force
        d['temperature_true'][i] = tr.winding_temperature
        d['x_hat'][i] = e.x
        d['theta_hat'][i], d['nis'][i], d['status'][i] = e.theta_e, e.nis, e.status
        d['innovation'][i] = e.innovation
        d['R_hat'][i] = e.resistance
        d['L_hat'][i] = e.inductance
        d['x_sensor'][i] = e.sensor_position
        d['x_ref'][i] = dq.position_ref
        d['u_cmd'][i] = c.u_ab
        d['enabled'][i] = c.enabled
        d['i_dq'][i] = (dq.i_d, dq.i_q)
        d['i_dq_ref'][i] = (dq.i_d_ref, dq.i_q_ref)
    trace.n = len(ks)
    trace.ks = np.array(ks)
    return trace


def read_diagnostics(path) -> dict:
    """Return {status name: (level, message, {key: value})} of the last /diagnostics of each."""
    ts = typestore()
    out = {}
    with Reader(pathlib.Path(path)) as reader:
        conns = [c for c in reader.connections if c.topic == '/diagnostics']
        for conn, _t, raw in reader.messages(connections=conns):
            for st in ts.deserialize_cdr(raw, conn.msgtype).status:
                out[st.name] = (int(st.level), st.message, {kv.key: kv.value for kv in st.values})
    return out
