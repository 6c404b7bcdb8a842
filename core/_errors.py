"""The one family of exceptions raised by the core.

Every message reads "Expected <what>, got <actual>", so that callers (and
tests) can show it as is. The service maps the whole family to HTTP 422.
"""

from __future__ import annotations


class RotationError(ValueError):
    """Base class of every error the core raises for invalid input.

    Parameters
    ----------
    message : str
        "Expected ..., got ..." text.
    field : str, optional
        Name of the offending argument, such as ``"quaternion"``.
    index : int, optional
        Position of the first offending rotation in the batch the core worked
        on: 0 for a single rotation, which is a batch of one (callers that
        know the input was single drop it). None when the error concerns the
        whole input rather than one rotation.
    """

    def __init__(self, message: str, *, field: str | None = None, index: int | None = None):
        super().__init__(message)
        self.message = message
        self.field = field
        self.index = index

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.message!r}, field={self.field!r}, index={self.index!r})"


class ShapeError(RotationError):
    """An array has the wrong shape, or batches have mismatched lengths."""


class NonFiniteError(RotationError):
    """An input holds NaN or an infinity."""


class InvalidRotationError(RotationError):
    """Values that do not describe a rotation: zero norm, reflection, not unit or not orthogonal beyond tolerance."""


class ConventionError(RotationError):
    """An unknown convention: Euler sequence, frame, unit, order or matrix convention."""


class DimensionError(RotationError):
    """A 2D/3D mismatch, or a 3D rotation that is not about z where a 2D one is required."""


class InterpolationError(RotationError):
    """Invalid keyframes or times, or an interpolation that is undefined at a requested time."""
