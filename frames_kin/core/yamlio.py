# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""YAML through libyaml's parser where PyYAML was built with it (several times faster than the
pure-Python one, same safe types), else the pure-Python safe loader."""
import yaml

__all__ = ['safe_load']

_LOADER = getattr(yaml, 'CSafeLoader', yaml.SafeLoader)


def safe_load(stream):
    """``yaml.safe_load`` with the fastest safe loader; raises ``yaml.YAMLError`` as it does."""
    return yaml.load(stream, Loader=_LOADER)
