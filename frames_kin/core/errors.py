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


class StaleDataError(ExtrapolationError):
    """A lookup at the latest time whose newest data is older than the caller's limit (the
    source stopped publishing): answering would give an old attitude as the current one."""


class FrameTreeError(TransformError, ValueError):
    """Adding an edge would break the tree: cycle, second parent, duplicate or bad values."""


class ConfigError(FramesKinError, ValueError):
    """A configuration file or parameter set is invalid; the message names the entry."""


class StationarityError(FramesKinError):
    """The rest period for bias estimation was not at rest."""


#: The code a service answer carries for an error, as tf2_msgs/TF2Error numbers them.
NO_ERROR, LOOKUP_ERROR, CONNECTIVITY_ERROR, EXTRAPOLATION_ERROR = 0, 1, 2, 3
INVALID_ARGUMENT_ERROR, TRANSFORM_ERROR = 4, 6
_CODES = ((FrameLookupError, LOOKUP_ERROR), (ConnectivityError, CONNECTIVITY_ERROR),
          (ExtrapolationError, EXTRAPOLATION_ERROR), (InvalidInputError, INVALID_ARGUMENT_ERROR),
          (ValueError, INVALID_ARGUMENT_ERROR), (OverflowError, INVALID_ARGUMENT_ERROR))


def error_code(exc):
    """The service code of an exception (``TRANSFORM_ERROR`` for any other refusal)."""
    return next((code for cls, code in _CODES if isinstance(exc, cls)), TRANSFORM_ERROR)


def error_from_code(code, message):
    """The exception a client raises for a failed answer: the type of ``code``, with ``message``."""
    cls = {LOOKUP_ERROR: FrameLookupError, CONNECTIVITY_ERROR: ConnectivityError,
           EXTRAPOLATION_ERROR: ExtrapolationError, INVALID_ARGUMENT_ERROR: InvalidInputError}.get(code, TransformError)
    return cls(message)
