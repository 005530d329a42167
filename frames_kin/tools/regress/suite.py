# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Regression suite files for ``frames-kin-regress``: cases of ``frames-kin-replay`` options.

::

    defaults: {params: params.yaml, tolerance_deg: 1.0e-9}
    references: refs          # optional: a case without reference/truth_topic compares with refs/<name>
    cases:
      - {name: coning_100hz, bag: bags/coning, reference: refs/coning}
      - {name: broad_02, bag: data/broad_02, truth_topic: /ground_truth/pose, truth_frame: enu,
         init_from_truth: true, bias_from_rest: 30, at: [46, 66, 96, 156], tolerance_deg: 9}

Every ``frames-kin-replay`` option may appear per case or under ``defaults``, spelled with
underscores (``--truth-topic`` is ``truth_topic``); ``reference`` is ``--compare``;
``timeout_s`` (default 600) stops a case that hangs. Paths are relative to the suite file.
An unknown key (with the nearest known one, if close), a missing name or bag, or two cases of
one name is a ``SuiteError``.
"""
import difflib
import math
import pathlib
import re

from ..errors import ToolError

__all__ = ['Case', 'load_suite', 'SuiteError']

#: Keys that name files (made absolute against the suite's folder).
PATH_KEYS = ('bag', 'params', 'frames', 'reference', 'output', 'plot')
#: Keys of our own (not replay options).
OWN_KEYS = ('name', 'bag', 'reference', 'timeout_s')
DEFAULT_TIMEOUT_S = 600.0


class SuiteError(ToolError):
    """The suite file cannot be used (exit 2)."""


class Case:
    """One case: ``name``, ``argv`` for frames-kin-replay, ``timeout_s``, ``reference``."""

    def __init__(self, name, argv, timeout_s, reference):
        """Plain record."""
        self.name, self.argv, self.timeout_s, self.reference = name, argv, timeout_s, reference

    def as_dict(self):
        """A picklable, JSON-able form (what the workers receive)."""
        return {'name': self.name, 'argv': list(self.argv), 'timeout_s': self.timeout_s}


def _replay_options():
    """{dest: action} of frames-kin-replay's options."""
    from ..replay import parser
    return {a.dest: a for a in parser()._actions if a.option_strings and a.dest not in ('help', 'version')}


def _argv(name, values):
    # the case's replay options as its command line (what the workers receive)
    from ..errors import ToolError
    from ..replay import from_values
    opts = {('compare' if k == 'reference' else k): v for k, v in values.items()
            if k not in OWN_KEYS or k == 'reference'}
    try:
        return from_values(values['bag'], opts)
    except ToolError as exc:
        raise SuiteError(f'case {name!r}: {exc}') from None


def _hint(key, known):
    """' (did you mean ...?)' for a near miss ('' for none), as the params file's warning."""
    close = difflib.get_close_matches(str(key).replace('-', '_'), sorted(known), n=1)
    return f' (did you mean {close[0]!r}?)' if close else ''


def load_suite(path):
    """The cases of a suite file, in file order (``SuiteError`` naming the case and the key)."""
    import yaml
    from ...core.yamlio import safe_load
    path = pathlib.Path(path)
    try:
        data = safe_load(path.read_text(encoding='utf-8'))
    except OSError as exc:
        raise SuiteError(f'suite {path}: {exc.strerror}') from None
    except yaml.YAMLError as exc:
        raise SuiteError(f'suite {path}: not valid YAML: {exc}') from None
    if not isinstance(data, dict) or not isinstance(data.get('cases'), list) or not data['cases']:
        raise SuiteError(f'suite {path}: expected a mapping with a non-empty list "cases"')
    unknown = sorted(set(data) - {'defaults', 'cases', 'references'}, key=str)
    if unknown:
        raise SuiteError(f'suite {path}: unknown top-level key {unknown[0]!r}'
                         f'{_hint(unknown[0], ("defaults", "cases", "references"))}')
    defaults = data.get('defaults') or {}
    if not isinstance(defaults, dict):
        raise SuiteError(f'suite {path}: defaults must be a mapping')
    opts = _replay_options()
    allowed = (set(opts) - {'in_bag'} | set(OWN_KEYS)) - {'compare'}
    base = path.resolve().parent
    refs = data.get('references')
    cases, names = [], set()
    for k, raw in enumerate(data['cases']):
        if not isinstance(raw, dict):
            raise SuiteError(f'suite {path}: case {k + 1} is not a mapping')
        name = raw.get('name')
        if not isinstance(name, str) or not re.fullmatch(r'[A-Za-z0-9_.-]+', name or ''):
            raise SuiteError(f'suite {path}: case {k + 1} needs a name of letters, digits, _ . - (got {name!r})')
        if name in names:
            raise SuiteError(f'suite {path}: two cases are named {name!r}')
        names.add(name)
        for where, d in (('defaults', defaults), (f'case {name!r}', raw)):
            bad = sorted(set(d) - allowed, key=str)
            if bad:
                raise SuiteError(f'suite {path}: {where}: unknown key {bad[0]!r}{_hint(bad[0], allowed)} '
                                 '(frames-kin-replay options with underscores, or name, bag, reference, timeout_s)')
        values = {**defaults, **raw}
        if 'bag' not in values:
            raise SuiteError(f'suite {path}: case {name!r} has no bag')
        if refs and 'reference' not in values and 'truth_topic' not in values:
            values['reference'] = str(pathlib.Path(refs) / name)
        for key in PATH_KEYS:
            if key in values and isinstance(values[key], str):
                values[key] = str((base / values[key]).resolve())
        t = values.get('timeout_s', DEFAULT_TIMEOUT_S)
        if isinstance(t, bool) or not isinstance(t, (int, float)) or not (0 < t < math.inf):
            raise SuiteError(f'suite {path}: case {name!r}: timeout_s must be a positive number, got {t!r}')
        values.setdefault('quiet', True)
        cases.append(Case(name, _argv(name, values), float(t), values.get('reference')))
    return cases
