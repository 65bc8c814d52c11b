"""psfm's exceptions: one per failure kind of the C++ library's Status.

Every message is the library's own, the same as the command line prints:
readers name the file and line, validation the track or frame.
"""


class Error(Exception):
    """Base class of psfm's errors."""


class InvalidInputError(Error, ValueError):
    """Malformed or inconsistent data (the message names file:line, frame or track)."""


class IoError(Error, OSError):
    """A file could not be opened, read or written."""


class UnsupportedError(Error, ValueError):
    """Valid input that a method cannot handle (the message says what can)."""


class FailedError(Error, RuntimeError):
    """A computation could not produce a usable result."""
