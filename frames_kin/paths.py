# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Where the installed config files are: the ament index (colcon, apt), else the share folder
of a pip install (``<prefix>/share/frames_kin``, data_files of setup.py), else this source tree.
No ROS is needed: a plain ``pip install`` finds its own copy."""
import pathlib
import site
import sys

PACKAGE = 'frames_kin'


def _candidates():
    try:
        from ament_index_python.packages import get_package_share_directory
        yield pathlib.Path(get_package_share_directory(PACKAGE))
    except (ImportError, LookupError, OSError, ValueError):
        pass
    for prefix in (sys.prefix, sys.exec_prefix, getattr(site, 'USER_BASE', None) or ''):
        if prefix:
            yield pathlib.Path(prefix, 'share', PACKAGE)
    yield pathlib.Path(__file__).resolve().parents[1]


def share_file(*parts):
    """``share/frames_kin/<parts>`` of the install that has it, else of this source tree."""
    for base in _candidates():
        p = base.joinpath(*parts)
        if p.exists():
            return p
    return pathlib.Path(__file__).resolve().parents[1].joinpath(*parts)
