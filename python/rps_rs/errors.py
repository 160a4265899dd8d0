"""The exceptions rps-rs raises for whole-call problems.

Bad arguments raise ``ValueError`` (or ``TypeError`` for a wrong type), with
a message naming the bad value and the valid range. Everything else that can
make a whole call fail derives from :class:`RpsError`. Per-element failures
are never exceptions: they come back as NaN plus a status code.
"""


class RpsError(Exception):
    """Base class of rps-rs errors that are not bad arguments (whole-call failures)."""


class EphemerisError(RpsError):
    """An SPK kernel is missing, corrupt, or does not cover the epoch."""


class OutputError(RpsError):
    """An output directory cannot be created or written."""


class ClusterError(RpsError):
    """A Dask scheduler cannot be reached, or the cluster cannot be started."""
