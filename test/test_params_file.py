# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Params files as the bag tools read them (core/config/params_file.py) against rcl itself:
sections that overlap (``/**``, wildcards, the node's own name, a namespace) apply in file
order, the later one winning, exactly as the node gets them.

Oracle: rcl's own YAML parser, through an rclpy context started with ``--params-file`` and a
node of attitude_node's name that declares what rcl gives it (no DDS traffic needed)."""
import textwrap

import pytest

from frames_kin.core.config.params_file import load_params_yaml
from frames_kin.core.config.schema import PARAMETERS
from support.env import require_ros

CASES = {
    'wildcard-then-node': ('/**:\n  ros__parameters: {output_decimation: 2, max_rate: 10.0}\n'
                           'attitude_node:\n  ros__parameters: {output_decimation: 3}\n', '/attitude_node'),
    'node-then-wildcard': ('attitude_node:\n  ros__parameters: {output_decimation: 3, max_rate: 12.0}\n'
                           '/**:\n  ros__parameters: {output_decimation: 2}\n', '/attitude_node'),
    'any-namespace-none': ('/**/attitude_node:\n  ros__parameters: {output_decimation: 4}\n'
                           '"*":\n  ros__parameters: {max_rate: 11.0}\n', '/attitude_node'),
    'namespace': ('/robot1/attitude_node:\n  ros__parameters: {output_decimation: 5, max_rate: 9.0}\n'
                  '/**:\n  ros__parameters: {max_rate: 8.0}\n'
                  '/robot2/attitude_node:\n  ros__parameters: {output_decimation: 6}\n', '/robot1/attitude_node'),
}


def _rcl_values(path, fqn):
    require_ros()
    import rclpy
    ns, _, name = fqn.rpartition('/')
    ctx = rclpy.Context()
    rclpy.init(args=['--ros-args', '--params-file', str(path)], context=ctx)
    try:
        node = rclpy.create_node(name, namespace=ns or '/', context=ctx, start_parameter_services=False,
                                 automatically_declare_parameters_from_overrides=True)
        try:
            return {n: p.value for n, p in node._parameters.items() if n in PARAMETERS}   # not rclpy's own
        finally:
            node.destroy_node()
    finally:
        rclpy.shutdown(context=ctx)


@pytest.mark.parametrize('case', sorted(CASES))
def test_overlapping_sections_apply_as_rcl_applies_them(case, tmp_path):
    text, fqn = CASES[case]
    path = tmp_path / 'params.yaml'
    path.write_text(textwrap.dedent(text))
    expected = _rcl_values(path, fqn)
    assert expected, 'rcl gave the node nothing: the case is wrong'
    got, warnings = load_params_yaml(path, node=fqn)
    assert got == pytest.approx(expected), (case, got, expected)
    assert warnings == []
