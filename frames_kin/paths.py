# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Where the installed config files are (ament index), with the source tree as fallback."""
import pathlib


def share_file(*parts):
    """``share/frames_kin/<parts>`` of the install, else the file of this source tree."""
    try:
        from ament_index_python.packages import get_package_share_directory
        p = pathlib.Path(get_package_share_directory('frames_kin'), *parts)
        if p.exists():
            return p
    except (ImportError, LookupError, OSError):
        pass
    return pathlib.Path(__file__).resolve().parents[1].joinpath(*parts)
