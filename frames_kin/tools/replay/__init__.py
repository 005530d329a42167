# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""frames-kin-replay: run a bag's IMU messages through the node's rules, offline.

Writes the node's output topics into a new rosbag2 bag and/or compares the attitude with a
reference bag or a ground-truth topic. Exit codes: 0 done (within tolerance), 1 outside the
tolerance, 2 bad input or output (nothing half-written is left behind).

As a library: ``replay(parse(argv))`` or ``replay(parse(from_values(bag, {...})))`` returns a
``ReplayResult``; ``main(argv)`` is the command.
"""
import sys

from .options import from_values, parse, parser
from .run import replay, ReplayResult
from ..errors import broken_pipe, ToolError

__all__ = ['from_values', 'main', 'parse', 'parser', 'replay', 'ReplayResult']


def main(argv=None):
    """Entry point; returns the exit code."""
    args = parser().parse_args(argv)
    try:
        return replay(args).rc
    except ToolError as exc:
        print(f'frames-kin-replay: error: {exc}', file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print('frames-kin-replay: interrupted; nothing written', file=sys.stderr)
        return 2
    except BrokenPipeError:      # `| head` closed stdout: stop as a Unix tool does, quietly
        return broken_pipe()
