"""One exception family; only :mod:`pfdem.cli` turns these into exit codes.

Under MPI an error is either *collective*, raised by every rank at once (a bad scene, which
every rank reads alike; a check reduced over all ranks, such as the stability check), or
raised by one rank only. The command line prints a collective error once, on rank 0, and
every rank returns its exit status; an error of one rank is printed by that rank and aborts
all of them (``MPI_Abort`` with the exit status), so that no rank waits in a collective the
failed one will never reach (:func:`pfdem.cli.main`).
"""


class PfdemError(Exception):
    """Base of every error pfdem raises on purpose (exit status 1).

    ``collective``: raised on every rank at once (see the module docstring).
    """

    exit_code = 1

    def __init__(self, message: str = "", collective: bool = False):
        super().__init__(message)
        self.collective = collective


class SceneError(PfdemError):
    """A bad scene value or command line (exit status 2).

    The message names the key, the value and what is allowed. Every rank reads the scene and
    the command line alike, so a scene error is collective.
    """

    exit_code = 2

    def __init__(self, message: str = "", collective: bool = True):
        super().__init__(message, collective)


class InstabilityError(PfdemError):
    """The simulation became numerically unstable (exit status 3)."""

    exit_code = 3


class MeshError(PfdemError):
    """The geometry could not be meshed as asked (exit status 1)."""
