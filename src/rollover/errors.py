"""The library's error base: every error a user can cause derives from :class:`RolloverError`.

The command line prints a :class:`RolloverError` (and an :class:`OSError`: a file that is not
there, a folder it cannot write) as one ``Error: ...`` line and exits 1; any other exception
is a bug and keeps its traceback. Each module's own error class (``VehicleError``,
``LogError``, ...) also derives from the built-in it has always been (``ValueError`` mostly),
so ``except ValueError`` in callers still catches it.
"""

from __future__ import annotations


class RolloverError(Exception):
    """Base of the errors a user can cause: a bad file, option value, log or name."""


class InputError(RolloverError, ValueError):
    """A bad value given to the library (an option out of range, a name it does not know).

    The message names the value and what it must be.
    """


class MissingExtraError(RolloverError, ImportError):
    """A feature needs a package of an optional extra that is not installed.

    The message is one line naming the feature, the package and the install command:
    ``reading MDF files needs asammdf: pip install "rollover[logs]"``. It is an
    :class:`ImportError` too, so ``except ImportError`` in callers still catches it.
    """
