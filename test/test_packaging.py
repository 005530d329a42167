# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The package as ROS users meet it: ament index, the executable, the generated service types."""
import ast
import os
import pathlib
import xml.etree.ElementTree as ET

from support.env import REPO, require_ros


def test_ros2_run_finds_exactly_one_attitude_node():
    require_ros()
    from ament_index_python.packages import get_package_prefix
    prefix = pathlib.Path(get_package_prefix('frames_kin'))
    exes = [p for p in (prefix / 'lib' / 'frames_kin').glob('attitude_node*')
            if p.is_file() and os.access(p, os.X_OK)]
    assert [p.name for p in exes] == ['attitude_node']


def test_transform_vector_type_round_trips():
    require_ros()
    from rclpy.serialization import deserialize_message, serialize_message

    from frames_kin_interfaces.srv import ListFrames, SetAttitude, TransformVector
    req = TransformVector.Request(source_frame='imu_link', target_frame='ned', kind=TransformVector.Request.VELOCITY)
    req.vector.x, req.point.z, req.stamp.sec = 1.5, -2.0, 7
    back = deserialize_message(serialize_message(req), TransformVector.Request)
    assert back == req and (TransformVector.Request.POINT, TransformVector.Request.VECTOR) == (0, 1)
    res = TransformVector.Response(success=False, message='frame unknown')
    assert deserialize_message(serialize_message(res), TransformVector.Response) == res
    for t in (SetAttitude.Request(mode=1), ListFrames.Response(frames=['a'], parents=[''])):
        assert deserialize_message(serialize_message(t), type(t)) == t


def test_srv_text_is_exactly_the_specified_one():
    text = (REPO / 'frames_kin_interfaces' / 'srv' / 'TransformVector.srv').read_text()
    fields = [ln.split('#')[0].strip() for ln in text.splitlines() if ln.split('#')[0].strip()]
    assert fields == ['uint8 POINT=0', 'uint8 VECTOR=1', 'uint8 VELOCITY=2', 'string source_frame',
                      'string target_frame', 'uint8 kind', 'geometry_msgs/Vector3 vector',
                      'geometry_msgs/Point point', 'builtin_interfaces/Time stamp', '---',
                      'uint8 NO_ERROR=0', 'uint8 LOOKUP_ERROR=1', 'uint8 CONNECTIVITY_ERROR=2',
                      'uint8 EXTRAPOLATION_ERROR=3', 'uint8 INVALID_ARGUMENT_ERROR=4', 'uint8 TRANSFORM_ERROR=6',
                      'bool success', 'string message', 'geometry_msgs/Vector3 vector',
                      'builtin_interfaces/Time stamp', 'uint8 error_code']


def test_package_xml_declares_dependencies():
    root = ET.parse(REPO / 'package.xml').getroot()
    assert root.get('format') == '3'
    deps = {e.text for e in root if e.tag.endswith('depend')}
    for d in ('rclpy', 'sensor_msgs', 'geometry_msgs', 'std_msgs', 'std_srvs', 'diagnostic_msgs',
              'builtin_interfaces', 'frames_kin_interfaces', 'python3-numpy', 'python3-yaml'):
        assert d in deps, d


def test_unreleased_rosdep_keys_are_defined_in_the_repo():
    # rosdistro has no key for rosbags; rosdep/frames_kin.yaml defines every such key we use
    import yaml
    root = ET.parse(REPO / 'package.xml').getroot()
    pip_keys = {e.text for e in root if e.tag.endswith('depend') and e.text.endswith('-pip')}
    defined = yaml.safe_load((REPO / 'rosdep' / 'frames_kin.yaml').read_text())
    assert pip_keys and pip_keys <= set(defined), (pip_keys, set(defined))
    for key in pip_keys:
        for os_name in ('ubuntu', 'debian'):
            assert defined[key][os_name]['pip']['packages'], (key, os_name)
    readme = (REPO / 'README.md').read_text()
    assert 'rosdep/frames_kin.yaml' in readme


def test_launch_file_parses_and_uses_launch_ros():
    src = (REPO / 'launch' / 'attitude.launch.py').read_text()
    tree = ast.parse(src)
    names = {n.name for n in tree.body if isinstance(n, ast.FunctionDef)}
    assert 'generate_launch_description' in names and 'launch_ros.actions' in src


def test_installed_share_has_configs():
    require_ros()
    from ament_index_python.packages import get_package_share_directory
    share = pathlib.Path(get_package_share_directory('frames_kin'))
    for f in ('package.xml', 'config/params.yaml', 'config/frames.yaml', 'launch/attitude.launch.py'):
        assert (share / f).exists(), f
