# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Our launch files without ``ros2 launch`` (launch and launch_ros are not on the registries):
stand-ins for the few launch / launch_ros classes they use, with launch_ros's keyword names, so
that ``generate_launch_description()`` runs here, and an evaluator that turns the description and
the ``name:=value`` arguments into the command lines launch_ros would start:
``<exe> <arguments> --ros-args -r __node:=<name> -r __ns:=/<namespace> --params-file <file>
-p <name>:=<value> -r <from>:=<to>`` (launch_ros writes dict parameters to a file; ``-p`` is the same)."""
import contextlib
import importlib.util
import sys
import types


class LaunchConfiguration:
    def __init__(self, variable_name, default=None):
        self.name, self.default = variable_name, default


class DeclareLaunchArgument:
    def __init__(self, name, *, default_value=None, description='', choices=None):
        self.name, self.default_value, self.description, self.choices = name, default_value, description, choices


class _Condition:
    def __init__(self, predicate_expression):
        self.expr = predicate_expression


class IfCondition(_Condition):
    negate = False


class UnlessCondition(_Condition):
    negate = True


class Node:
    """launch_ros.actions.Node's keywords (a wrong one is a TypeError, as there)."""

    def __init__(self, *, executable, package=None, name=None, namespace=None, exec_name=None, parameters=None,
                 remappings=None, ros_arguments=None, arguments=None, output='log', condition=None,
                 respawn=False, respawn_delay=None, emulate_tty=False, additional_env=None):
        self.executable, self.package, self.name, self.namespace = executable, package, name, namespace
        self.parameters, self.remappings, self.arguments = parameters or [], remappings or [], arguments or []
        self.ros_arguments, self.condition = ros_arguments or [], condition


class GroupAction:
    def __init__(self, actions, *, scoped=True, forwarding=True, launch_configurations=None, condition=None):
        self.actions, self.scoped = actions, scoped


class PythonLaunchDescriptionSource:
    def __init__(self, launch_file_path):
        self.path = launch_file_path


class IncludeLaunchDescription:
    def __init__(self, launch_description_source, *, launch_arguments=None, condition=None):
        self.source, self.launch_arguments = launch_description_source, list(launch_arguments or [])


class LaunchDescription:
    def __init__(self, initial_entities=None):
        self.entities = list(initial_entities or [])


_MODULES = {
    'launch': {'LaunchDescription': LaunchDescription},
    'launch.actions': {'DeclareLaunchArgument': DeclareLaunchArgument, 'GroupAction': GroupAction,
                       'IncludeLaunchDescription': IncludeLaunchDescription},
    'launch.conditions': {'IfCondition': IfCondition, 'UnlessCondition': UnlessCondition},
    'launch.substitutions': {'LaunchConfiguration': LaunchConfiguration},
    'launch.launch_description_sources': {'PythonLaunchDescriptionSource': PythonLaunchDescriptionSource},
    'launch_ros': {}, 'launch_ros.actions': {'Node': Node},
}


@contextlib.contextmanager
def _stubs(share):
    saved = {k: sys.modules.get(k) for k in [*_MODULES, 'ament_index_python', 'ament_index_python.packages']}
    try:
        for name, attrs in _MODULES.items():
            m = types.ModuleType(name)
            m.__dict__.update(attrs)
            sys.modules[name] = m
        if share is not None:
            ai, pk = types.ModuleType('ament_index_python'), types.ModuleType('ament_index_python.packages')
            pk.get_package_share_directory = lambda pkg: str(share)
            sys.modules['ament_index_python'], sys.modules['ament_index_python.packages'] = ai, pk
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                sys.modules.pop(k, None)
            else:
                sys.modules[k] = v


def description(path, share=None):
    """``generate_launch_description()`` of the file at ``path`` (``share``: the package's share
    directory it should see; None: the ament index's)."""
    with _stubs(share):
        spec = importlib.util.spec_from_file_location('frames_kin_launch_under_test', str(path))
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        return mod.generate_launch_description()


def _text(value, ctx):
    if isinstance(value, LaunchConfiguration):
        if value.name not in ctx:
            raise KeyError(f'launch configuration {value.name!r} is not declared')
        return ctx[value.name]
    if isinstance(value, (list, tuple)):
        return ''.join(_text(v, ctx) for v in value)
    return str(value)


def _true(cond, ctx):
    if cond is None:
        return True
    v = _text(cond.expr, ctx).strip().lower()
    if v not in ('true', 'false', '1', '0'):
        raise ValueError(f'condition on {v!r}: launch takes true/false/1/0')
    return (v in ('true', '1')) != cond.negate


def commands(path, arguments=None, share=None):
    """``(declared argument names, [(executable, arguments, ros_args)])`` of the launch file with
    ``name:=value`` ``arguments`` (a dict), as ``ros2 launch`` would start them."""
    declared, out = [], []
    _walk(description(path, share).entities, dict(arguments or {}), declared, out, share)
    return declared, out


def _walk(entities, ctx, declared, out, share):
    for e in entities:
        if isinstance(e, DeclareLaunchArgument):
            declared.append(e.name)
            if e.name not in ctx:
                if e.default_value is None:
                    raise KeyError(f'launch argument {e.name!r} is required')
                ctx[e.name] = _text(e.default_value, ctx)
        elif isinstance(e, GroupAction):
            _walk(e.actions, dict(ctx) if e.scoped else ctx, declared, out, share)
        elif isinstance(e, IncludeLaunchDescription):
            child = dict(ctx)
            child.update({_text(k, ctx): _text(v, ctx) for k, v in e.launch_arguments})
            sub_declared = []
            _walk(description(_text(e.source.path, ctx), share).entities, child, sub_declared, out, share)
        elif isinstance(e, Node) and _true(e.condition, ctx):
            ros = ['-r', f'__node:={_text(e.name, ctx)}']
            ns = _text(e.namespace, ctx).strip('/') if e.namespace is not None else ''
            if ns:
                ros += ['-r', f'__ns:=/{ns}']
            for p in e.parameters:
                if isinstance(p, dict):
                    for k, v in p.items():
                        ros += ['-p', f'{k}:={_text(v, ctx)}']
                else:
                    ros += ['--params-file', _text(p, ctx)]
            for a, b in e.remappings:
                ros += ['-r', f'{_text(a, ctx)}:={_text(b, ctx)}']
            out.append((_text(e.executable, ctx), [_text(a, ctx) for a in e.arguments], ros))
