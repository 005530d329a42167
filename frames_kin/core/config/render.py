# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The files rendered from the schema: ``config/params.yaml`` (every parameter at its default,
with its doc, unit, range or choices and read-only mark) and ``docs/parameters.md`` (the table).

From the repository root: ``python -m frames_kin.core.config.render --write`` rewrites both,
``--check`` exits 1 naming the ones that differ from the schema.
"""
import argparse
import pathlib
import sys
import textwrap

from .schema import describe, NODE_NAME, PARAMETERS, range_text, SECTIONS, type_name

__all__ = ['COMMAND', 'FILES', 'parameters_md', 'params_yaml']

COMMAND = 'python -m frames_kin.core.config.render --write'
_COMMENT_AT = 46         # the column of a trailing comment
_WIDTH = 140          # of a line with a trailing comment; longer: the comment goes above
_WRAP = 100


def _scalar(v):
    """A default as YAML writes it, read back as the same value by rcl and PyYAML."""
    if isinstance(v, bool):
        return 'true' if v else 'false'
    if isinstance(v, list):
        return '[' + ', '.join(_scalar(x) for x in v) + ']'
    if isinstance(v, str):
        import yaml
        return v if v and yaml.safe_load(v) == v else f"'{v}'"
    return repr(v)


def _comment(indent, text):
    return textwrap.wrap(text, _WRAP, break_on_hyphens=False, break_long_words=False,
                         initial_indent=indent + '# ', subsequent_indent=indent + '# ')


def params_yaml():
    """``config/params.yaml``: every parameter at its default under ``/**``, in sections."""
    ind = ' ' * 4
    out = [f'# {NODE_NAME} parameters; frames-kin-replay reads this same file. Generated from',
           f'# frames_kin/core/config/schema.py: edit there, then run `{COMMAND}`.',
           '# A comment gives the doc [unit; range, inclusive, or choices; read-only]. Units: SI and',
           '# radians, degrees only where the name ends in _deg; integers are fine where a float is meant.',
           '# "/**" applies to the node under any namespace or name (rcl\'s wildcard); a section',
           f'# "/robot1/{NODE_NAME}:" would apply to that node only. The table: docs/parameters.md.',
           '/**:', '  ros__parameters:']
    for name in PARAMETERS:
        if name in SECTIONS:
            out += ([''] if out[-1] != '  ros__parameters:' else []) + _comment(ind, '{}. {}'.format(*SECTIONS[name]))
        line = f'{ind}{name}: {_scalar(PARAMETERS[name].default)}'
        inline = f'{line:<{_COMMENT_AT - 1}} # {describe(name)}'
        out += [inline] if len(inline) <= _WIDTH else _comment(ind, describe(name)) + [line]
    return '\n'.join(out) + '\n'


def _cell(text):
    return str(text).replace('|', '\\|')


def parameters_md():
    """``docs/parameters.md``: the table of every parameter, by section."""
    out = [f'# {NODE_NAME} parameters', '',
           f'<!-- Generated from frames_kin/core/config/schema.py by `{COMMAND}`: edit there. -->', '',
           'Every parameter of the node and the bag tools; `config/params.yaml` lists them at their defaults. '
           'Ranges are inclusive; a float parameter takes an integer; a read-only one is set at start only. '
           'The rules between parameters (refused or warned about, naming both): docs/node.md.']
    head = ['| name | type | default | unit | range / choices | read-only | doc |', '|---|---|---|---|---|---|---|']
    for name, p in PARAMETERS.items():
        if name in SECTIONS:
            title, note = SECTIONS[name]
            out += ['', f'## {title}', '', note, ''] + head
        allowed = range_text(name) or ', '.join(f'`{c}`' for c in p.choices or ())
        out.append('| ' + ' | '.join(_cell(c) for c in (
            f'`{name}`', type_name(name), f'`{_scalar(p.default)}`', p.unit, allowed, 'yes' if p.read_only else '',
            p.doc)) + ' |')
    return '\n'.join(out) + '\n'


#: Each rendered file, by its path in the repository.
FILES = {'config/params.yaml': params_yaml, 'docs/parameters.md': parameters_md}


def main(argv=None):
    """``--write`` the rendered files under ``--root`` (default: here), or ``--check`` them."""
    ap = argparse.ArgumentParser(prog='python -m frames_kin.core.config.render', description=__doc__.split('\n\n')[0])
    ap.add_argument('--root', default='.', help='the repository root (default: the current folder)')
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument('--write', action='store_true', help='rewrite the files')
    g.add_argument('--check', action='store_true', help='exit 1 if a file differs from the schema')
    a = ap.parse_args(argv)
    stale = []
    for rel, render in FILES.items():
        path = pathlib.Path(a.root) / rel
        text = render()
        if a.write:
            path.write_text(text, encoding='utf-8')
        elif not path.is_file() or path.read_text(encoding='utf-8') != text:
            stale.append(rel)
    if stale:
        print(f'not current: {", ".join(stale)}; run {COMMAND}', file=sys.stderr)
    return 1 if stale else 0


if __name__ == '__main__':
    sys.exit(main())
