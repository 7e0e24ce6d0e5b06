"""One registry type for everything chosen by name: models, observers, controllers, procedures, maneuvers.

A :class:`Registry` maps a command-line name to an item (a model spec, a factory, a module),
in registration order: the order the command line's choices and the "known: ..." lists show.
A test or a plug-in adds an entry for the length of a ``with`` block::

    with MODELS.registered("toy", spec):
        simulate(vehicle, maneuver, speed, model="toy")

Looking up a name nobody registered raises an :class:`UnknownNameError` (or the registry's own
subclass of it) naming the known ones; it is a :class:`~rollover.errors.RolloverError`, so the
command line prints it as one line.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from typing import Generic, TypeVar

from .errors import RolloverError

T = TypeVar("T")


class UnknownNameError(RolloverError, KeyError, ValueError):
    """No entry is registered under a name; the message names the known ones."""

    def __str__(self) -> str:
        # a KeyError quotes its message; this one reads as the sentence it is
        return str(self.args[0]) if self.args else ""


class NameTakenError(RolloverError, ValueError):
    """An entry is already registered under the name."""


class Registry(Mapping[str, T], Generic[T]):
    """Named entries of one kind, in registration order.

    Reads like a read-only mapping (``reg[name]``, ``name in reg``, ``list(reg)``,
    ``reg.items()``); changes go through :meth:`register`, :meth:`unregister` and
    :meth:`registered`.

    Parameters
    ----------
    kind : str
        What an entry is, for the messages (``"model"``: "unknown model 'x'; known: ...").
    error : type, optional
        The error an unknown name raises, built from the message alone: by default
        :class:`UnknownNameError`; a module's own :class:`~rollover.errors.RolloverError`
        (``EstimationError``, ``ManeuverError``) where callers catch that.
    """

    def __init__(self, kind: str, error: type[RolloverError] = UnknownNameError) -> None:
        self.kind = kind
        self.error = error
        self._items: dict[str, T] = {}

    def register(self, name: str, item: T, *, replace: bool = False) -> T:
        """Register ``item`` under ``name``.

        Parameters
        ----------
        name : str
            Command-line name.
        item : object
            The entry.
        replace : bool
            Allow replacing an entry of the same name (it keeps its place in the order).

        Returns
        -------
        object
            ``item``.

        Raises
        ------
        NameTakenError
            If the name is taken and ``replace`` is false.
        """
        if not isinstance(name, str) or not name:
            raise ValueError(f"a {self.kind} needs a name, got {name!r}")
        if name in self._items and not replace:
            raise NameTakenError(f"a {self.kind} named {name!r} is already registered")
        self._items[name] = item
        return item

    def unregister(self, name: str) -> T:
        """Remove an entry.

        Parameters
        ----------
        name : str
            Its name.

        Returns
        -------
        object
            The removed entry.

        Raises
        ------
        UnknownNameError
            If nothing has that name.
        """
        item = self[name]
        del self._items[name]
        return item

    @contextmanager
    def registered(self, name: str, item: T) -> Iterator[T]:
        """Register an entry for the length of a ``with`` block.

        Parameters
        ----------
        name : str
            Its name; it must be free.
        item : object
            The entry.

        Yields
        ------
        object
            ``item``.
        """
        self.register(name, item)
        try:
            yield item
        finally:
            self._items.pop(name, None)

    def names(self) -> tuple[str, ...]:
        """The registered names, in registration order.

        Returns
        -------
        tuple of str
        """
        return tuple(self._items)

    def get(self, name: str, default: T | None = None) -> T | None:
        """The entry of a name, or ``default`` when nothing has that name.

        Parameters
        ----------
        name : str
            Its name.
        default : object, optional
            What an unknown name gives.

        Returns
        -------
        object
        """
        return self._items.get(name, default) if name in self else default

    def unknown(self, name: object) -> RolloverError:
        """The error for a name nobody registered: ``unknown KIND 'name'; known: a, b``.

        Parameters
        ----------
        name : object
            The name asked for.

        Returns
        -------
        RolloverError
            Of this registry's ``error`` class, to raise.
        """
        return self.error(f"unknown {self.kind} {name!r}; known: {', '.join(self._items)}")

    def __getitem__(self, name: str) -> T:
        try:
            return self._items[name]
        except (KeyError, TypeError):  # TypeError: an unhashable name
            raise self.unknown(name) from None

    def __contains__(self, name: object) -> bool:
        try:
            return name in self._items
        except TypeError:
            return False

    def __delitem__(self, name: str) -> None:
        # ``del REG[name]``: what code that held the registry as a dict wrote
        self.unregister(name)

    def __iter__(self) -> Iterator[str]:
        return iter(tuple(self._items))

    def __len__(self) -> int:
        return len(self._items)

    def __repr__(self) -> str:
        return f"Registry({self.kind!r}: {', '.join(self._items)})"
