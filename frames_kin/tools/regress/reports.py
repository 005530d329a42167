# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The outputs of ``frames-kin-regress``: JUnit XML (the dialect colcon test-result, Jenkins
and GitLab read: ``testsuites/testsuite/testcase`` with ``failure``/``error`` and
``properties``), JSON, and an HTML index of per-case plots. Every file is written whole or not
at all (a temporary file renamed onto the target)."""
import html
import json
import os
import pathlib
import tempfile
import xml.etree.ElementTree as ET

__all__ = ['atomic_write', 'junit_xml', 'results_json', 'write_index']


def atomic_write(path, text):
    """``text`` into ``path`` through a temporary file in the same folder."""
    path = pathlib.Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f'.{path.name}.', dir=path.parent)
    try:
        with os.fdopen(fd, 'w', encoding='utf-8') as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        with_missing_ok(tmp)
        raise


def with_missing_ok(p):
    """Remove a file that may not exist."""
    try:
        os.unlink(p)
    except FileNotFoundError:
        pass


def _props(res):
    f = res.get('figures') or {}
    out = [(k, f[k]) for k in ('max_deg', 'rms_deg', 'samples', 'attitudes') if f.get(k) is not None]
    out += [(f'error_at_{a}s_deg', e) for a, e in (f.get('at') or {}).items()]
    return out


def junit_xml(suite_name, results):
    """The JUnit XML text of the results (one testcase per case)."""
    fails = sum(r['status'] == 'failed' for r in results)
    errs = sum(r['status'] == 'error' for r in results)
    total = sum(r.get('time_s', 0.0) for r in results)
    root = ET.Element('testsuites', name=suite_name, tests=str(len(results)), failures=str(fails),
                      errors=str(errs), time=f'{total:.3f}')
    ts = ET.SubElement(root, 'testsuite', name=suite_name, tests=str(len(results)), failures=str(fails),
                       errors=str(errs), skipped='0', time=f'{total:.3f}')
    for r in results:
        tc = ET.SubElement(ts, 'testcase', classname=f'frames_kin_regress.{suite_name}', name=r['name'],
                           time=f'{r.get("time_s", 0.0):.3f}')
        props = _props(r)
        if props:
            pe = ET.SubElement(tc, 'properties')
            for k, v in props:
                ET.SubElement(pe, 'property', name=k, value=repr(v) if isinstance(v, float) else str(v))
        if r['status'] == 'failed':
            ET.SubElement(tc, 'failure', message=r['message'], type='OutsideTolerance').text = r['message']
        elif r['status'] == 'error':
            ET.SubElement(tc, 'error', message=r['message'].splitlines()[0] if r['message'] else 'error',
                          type='CaseError').text = r['message']
        elif r.get('message'):
            ET.SubElement(tc, 'system-out').text = r['message']
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding='unicode') + '\n'


def results_json(suite_name, results):
    """The JSON text: the suite's name and every case's status, message and figures (no
    timings, so two runs of the same inputs give the same text)."""
    cases = [{k: r[k] for k in ('name', 'status', 'message', 'figures')} for r in results]
    return json.dumps({'suite': suite_name, 'cases': cases}, indent=2, sort_keys=True) + '\n'


def write_index(folder, suite_name, results, plots):
    """``index.html`` in ``folder``: one row per case with its status, figures and plot."""
    rows = []
    for r in results:
        f = r.get('figures') or {}
        fig = ', '.join(f'{k} {v:.6g}' for k, v in (('max', f.get('max_deg')), ('RMS', f.get('rms_deg')))
                        if v is not None)
        img = f'<img src="{html.escape(plots[r["name"]])}" width="480">' if r['name'] in plots else ''
        rows.append(f'<tr class="{r["status"]}"><td>{html.escape(r["name"])}</td><td>{r["status"]}</td>'
                    f'<td>{html.escape(fig)}</td><td><pre>{html.escape(r.get("message", ""))}</pre></td>'
                    f'<td>{img}</td></tr>')
    text = ('<!DOCTYPE html>\n<html><head><meta charset="utf-8"><title>' + html.escape(suite_name) +
            '</title><style>.failed{background:#fdd}.error{background:#fcb}.passed{background:#dfd}'
            'td{vertical-align:top;padding:4px}</style></head><body>\n<h1>' + html.escape(suite_name) +
            '</h1>\n<table>\n<tr><th>case</th><th>status</th><th>figures (deg)</th><th>message</th>'
            '<th>plot</th></tr>\n' + '\n'.join(rows) + '\n</table></body></html>\n')
    atomic_write(pathlib.Path(folder) / 'index.html', text)
