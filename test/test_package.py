"""The package as others install it: package.xml names what the code imports, and nothing else."""

import ast
import pathlib
import sys
import xml.etree.ElementTree as ET

ROOT = pathlib.Path(__file__).resolve().parents[1]

# import name -> rosdep key (ROS packages are their own key)
KEYS = {'numpy': 'python3-numpy', 'scipy': 'python3-scipy', 'yaml': 'python3-yaml',
        'matplotlib': 'python3-matplotlib', 'filterpy': 'python3-filterpy',
        'rosbags': 'python3-rosbags-pip', 'canopen': 'python3-canopen-pip', 'can': 'python3-can',
        'pytest': 'python3-pytest',
        'mcap': 'python3-mcap-ros2-support-pip', 'mcap_ros2': 'python3-mcap-ros2-support-pip'}
LOCAL = {'motor_drive', 'conftest', 'graph_helpers'}
# run-time dependencies that no import shows: the file that needs each, and what it uses
RUNTIME = {'python3-serial': ('motor_drive/canbus/bus.py', "'slcan'"),   # python-can imports it
           'socat': ('motor_drive/tools/can_demo.py', "['socat'")}


def _imports(paths) -> set:
    found = set()
    for path in paths:
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                found |= {a.name.split('.')[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                found.add(node.module.split('.')[0])
    return {m for m in found if m not in sys.stdlib_module_names and m not in LOCAL}


def _depends(tag: str) -> set:
    return {e.text for e in ET.parse(ROOT / 'package.xml').getroot().iter(tag)}


def test_package_xml_declares_every_import_and_no_other():
    code = [*(ROOT / 'motor_drive').rglob('*.py'), *(ROOT / 'launch').glob('*.py')]
    needed = {KEYS.get(m, m) for m in _imports(code)}
    declared = _depends('exec_depend')
    assert needed - declared == set(), 'imported but not declared'
    assert declared - needed - set(RUNTIME) == set(), 'declared but not imported'
    for key, (path, use) in RUNTIME.items():
        assert use in (ROOT / path).read_text(), f'{key} declared, but {path} no longer uses it'


def test_package_xml_declares_the_test_imports():
    needed = {KEYS.get(m, m) for m in _imports((ROOT / 'test').rglob('*.py'))}
    assert needed - _depends('exec_depend') - _depends('test_depend') == set()


def test_fastdds_shm_clean_runs_in_the_venv():
    """scripts/test.sh cleans the segments of killed nodes (before: no psutil, always failed)."""
    import subprocess
    tool = pathlib.Path(sys.prefix) / 'tools' / 'fastdds' / 'fastdds.py'
    done = subprocess.run([sys.executable, str(tool), 'shm', 'clean'], capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stdout + done.stderr


def test_every_command_the_readme_shows_exists():
    """Before: the README's .venv/bin/motor_drive_* lines failed (scripts in .venv/lib)."""
    import re
    text = (ROOT / 'README.md').read_text()
    commands = set(re.findall(r'\.venv/bin/([A-Za-z_]+)', text))
    assert {'motor_drive_suite', 'motor_drive_scenario', 'motor_drive_startstop'} <= commands
    for name in commands:
        exe = ROOT / '.venv' / 'bin' / name
        assert exe.exists(), f'README shows .venv/bin/{name}, which setup does not install'
    for name in re.findall(r'^(scripts/[a-z_]+\.sh)', text, flags=re.M):
        assert (ROOT / name).exists(), name
