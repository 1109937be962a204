"""One exception family; only :mod:`pfdem.cli` turns these into exit codes."""


class PfdemError(Exception):
    """Base of every error pfdem raises on purpose (exit status 1)."""

    exit_code = 1


class SceneError(PfdemError):
    """A bad scene value or command line (exit status 2).

    The message names the key, the value and what is allowed.
    """

    exit_code = 2


class InstabilityError(PfdemError):
    """The simulation became numerically unstable (exit status 3)."""

    exit_code = 3


class MeshError(PfdemError):
    """The geometry could not be meshed as asked (exit status 1)."""
