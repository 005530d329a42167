# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""A ROS 2 params file read the way rcl reads it, for the bag tools (the node gets the same
values from rcl): sections ``/**``, ``attitude_node``, ``/ns/attitude_node`` (and rcl's
``*`` / ``**`` wildcards) apply in file order; values validated as the node's.
"""
import re

from .schema import NODE_NAME, PARAMETERS, ROS_KEYS, unknown_keys_warning, validate
from ..errors import ConfigError

__all__ = ['load_params_yaml']


def _section_matches(key, fqn):
    """rcl's rule: a section key names a node by its fully qualified name, with wildcards
    ``*`` (one name token) and ``**`` (any number of namespace levels)."""
    k = key if key.startswith('/') else '/' + key
    parts = []
    for part in k.strip('/').split('/'):
        parts.append('(/[^/]+)*' if part == '**' else '/[^/]+' if part == '*' else '/' + re.escape(part))
    return re.match('^' + ''.join(parts) + '$', fqn) is not None


def _sections(data, prefix=''):
    """(node key, ros__parameters) of a params mapping, nested namespace keys joined."""
    for k, v in data.items():
        if not isinstance(v, dict):
            continue
        key = f'{prefix}/{str(k).strip("/")}' if prefix else str(k)
        if isinstance(v.get('ros__parameters'), dict):
            yield key, v['ros__parameters']
        else:
            yield from _sections(v, key)


def _flat(params, prefix=''):
    # rcl's rule: nested keys are one dotted name (diagnostic_updater: {period: 2} = diagnostic_updater.period)
    out = {}
    for k, v in params.items():
        if isinstance(v, dict):
            out.update(_flat(v, f'{prefix}{k}.'))
        else:
            out[f'{prefix}{k}'] = v
    return out


def load_params_yaml(path, node=None):
    """``(values, warnings)``: the parameters a params file gives attitude_node.

    ``node``: the node's fully qualified name (``/ns/attitude_node``). By default the sections
    for any namespace are taken when they name one node; several namespaces need ``node``.
    Values are validated as the node's (schema.validate); ConfigError names the file and the problem.
    """
    import yaml
    from ..yamlio import safe_load
    try:
        with open(path, encoding='utf-8') as f:
            data = safe_load(f) or {}
    except OSError as exc:
        raise ConfigError(f'params file {path}: {exc.strerror}') from None
    except yaml.YAMLError as exc:
        raise ConfigError(f'params file {path}: not valid YAML: {exc}') from None
    if not isinstance(data, dict):
        raise ConfigError(f'params file {path}: expected a mapping of node names')
    sections = list(_sections(data))
    if node is None:
        named = sorted({('/' + k.lstrip('/')) for k, _ in sections
                        if '*' not in k and k.rstrip('/').split('/')[-1] == NODE_NAME})
        if len(named) > 1:
            raise ConfigError(f'params file {path}: sections for several {NODE_NAME} nodes '
                              f'({", ".join(named)}): choose one (--node)')
        node = named[0] if named else '/' + NODE_NAME
    use = [v for k, v in sections if _section_matches(k, node)]
    if not use:
        raise ConfigError(f'params file {path}: no section applies to {node} (expected '
                          f'"{NODE_NAME}:", "/**:" or "/<namespace>/{NODE_NAME}:" with ros__parameters)')
    raw = {}
    for sect in use:
        raw.update(_flat(sect))
    warnings = []
    w = unknown_keys_warning(raw, f'params file {path}')
    if w:
        warnings.append(w)
    out = {}
    for k, v in raw.items():
        if k in PARAMETERS:
            try:
                out[k] = validate(k, v)
            except ConfigError as exc:
                raise ConfigError(f'params file {path}: {exc}') from None
        elif k in ROS_KEYS:
            out[k] = v
    return out, warnings
