"""Exceptions raised by curvbake. Each message is the one line ``curvbake`` (the CLI) prints."""


class CurvbakeError(Exception):
    """Base class of every curvbake failure."""


class InputError(CurvbakeError):
    """The input (file or mesh) is invalid or unsupported; the message names the file and object."""


class ResourceError(CurvbakeError):
    """The work would need more memory than allowed (``max_memory=``, ``CURVBAKE_MAX_MEMORY``)."""


class UsageError(CurvbakeError, ValueError):
    """An option or argument is wrong (an unknown preset, a bad ``pack=``, ...)."""


class IoError(CurvbakeError, OSError):
    """Reading or writing a file failed (missing input, unwritable output folder, ...)."""


__all__ = ["CurvbakeError", "InputError", "ResourceError", "UsageError", "IoError"]
