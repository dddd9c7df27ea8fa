"""The one error hierarchy of wirecal.

Every error raised for a user mistake derives from :class:`WirecalError` and from the builtin
it really is, so callers can catch either (``except ValueError`` or ``except WirecalError``).
Messages name the file, row, column or field, what was expected and what came; the CLI
prints them as one line and exits with code 2.
"""

from __future__ import annotations


class WirecalError(Exception):
    """Base class of every error wirecal raises on purpose."""


class DataError(ValueError, WirecalError):
    """Input values are wrong: shapes, NaN, out-of-range numbers, inconsistent sizes."""


class FileFormatError(DataError):
    """A robot, rig, or measurement file does not follow DESIGN.md section 5.

    The message starts with the file name and names the field (and row) at fault.
    """


class ModelError(ValueError, WirecalError):
    """A model is inconsistent: unknown parameter or axis names, bad coupling, bad limits."""
