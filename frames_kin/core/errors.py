# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""One exception tree for the whole core: catch ``FramesKinError`` for all of them.

Input errors are also ``ValueError`` and frame-tree lookups also ``LookupError`` so that
generic callers keep working.
"""


class FramesKinError(Exception):
    """Root of every error raised by frames_kin."""


class InvalidInputError(FramesKinError, ValueError):
    """An argument is malformed; the message names the function, the argument and the value."""


class ShapeError(InvalidInputError):
    """An array or tuple has the wrong shape or length."""


class NonFiniteError(InvalidInputError):
    """An input holds NaN or infinity."""


class NotUnitQuaternionError(InvalidInputError):
    """A quaternion's norm differs from 1 by more than the tolerance."""


class NotRotationMatrixError(InvalidInputError):
    """A matrix is not orthonormal with determinant +1 within the tolerance."""


class NotTransformError(InvalidInputError):
    """A 4x4 matrix is not a homogeneous rigid transform."""


class UnknownSequenceError(InvalidInputError):
    """An Euler/fixed-angle sequence name or integrator name is not known."""


class GimbalLockError(FramesKinError, ArithmeticError):
    """Euler-angle kinematics are singular at this attitude (pitch near +-90 deg)."""


class TransformError(FramesKinError):
    """Root of the frame-tree errors (like tf2's TransformException)."""


class FrameLookupError(TransformError, LookupError):
    """A frame name is unknown (or empty)."""


class ConnectivityError(TransformError):
    """Both frames exist but no path joins them (different trees)."""


class ExtrapolationError(TransformError):
    """The requested time lies outside the history held for an edge on the path."""


class FrameTreeError(TransformError, ValueError):
    """Adding an edge would break the tree: cycle, second parent, duplicate or bad values."""


class ConfigError(FramesKinError, ValueError):
    """A configuration file or parameter set is invalid; the message names the entry."""


class StationarityError(FramesKinError):
    """The rest period for bias estimation was not at rest."""
