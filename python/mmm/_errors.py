"""The exceptions and warnings of the `mmm` package.

Every failure of a library call raises a subclass of :class:`Error` whose message is the one the
``mmm`` command prints after ``error:``. Warnings (data missing, guessed or clamped: the CLI's
exit code 3) are issued with :func:`warnings.warn` as a subclass of :class:`MmmWarning`; its
``kind`` is the CLI's warning kind (``truncated``, ``guessed``, …).
"""


class Error(Exception):
    """Any failure of the MMM suite; the message is the CLI's."""


class ReadError(Error):
    """An input file could not be read (missing, not a regular file, I/O failure)."""


class FormatError(ReadError):
    """An input file is not of the format it claims, or is malformed (names file and place)."""


class FitError(Error):
    """Fitting the reference model to markers failed (no usable markers, bad options)."""


class ModelError(Error):
    """A motion's kinematic model could not be found or built."""


class RobotError(Error):
    """A robot or its profile could not be loaded, or retargeting failed."""


class HandoverError(Error):
    """Building, loading or querying a handover database failed."""


class OutputError(Error):
    """An output could not be written (no partial file is left)."""


class MmmWarning(UserWarning):
    """Data was missing, guessed, clamped or contradicted; ``kind`` says which."""

    kind = None


def _warning_class(kind):
    name = "".join(part.capitalize() for part in kind.split("_")) + "Warning"
    doc = f"An MMM warning of kind ``{kind}``."
    return type(name, (MmmWarning,), {"kind": kind, "__doc__": doc, "__module__": "mmm"})


WARNING_KINDS = (
    "truncated",
    "layout_guessed",
    "scale_conflict",
    "data_dropped",
    "value_clamped",
    "guessed",
    "contradicted",
)

# One subclass per kind: TruncatedWarning, LayoutGuessedWarning, …
WARNINGS = {kind: _warning_class(kind) for kind in WARNING_KINDS}
