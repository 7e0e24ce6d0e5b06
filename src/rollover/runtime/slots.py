"""Slot layouts of the compiled models' vectors, declared once and numbered by code.

A model's output vector ``aux`` is a float64 array read by slot. Its layout is one ordered
declaration of blocks, a block one slot (``"ltr"``) or one slot a wheel or side
(``("fz", WHEELS)``: ``fz_fl``, ``fz_fr``, ...). :class:`SlotLayout` numbers the blocks
contiguously from 0; the model module then binds its ``AUX_*`` constants to
:meth:`SlotLayout.offset`, as plain module-level ints, which numba folds into the compiled
code as constants (it cannot read attributes of a Python object).
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType

WHEELS = ("fl", "fr", "rr", "rl")  # the full car's corners, in its slot order


class SlotLayout:
    """Named blocks of consecutive slots, numbered in declaration order from 0.

    Parameters
    ----------
    *blocks : str or (str, tuple of str)
        The blocks in slot order: a name (one slot), or a name and the suffixes of its
        slots (one slot a suffix, named ``f"{name}_{suffix}"``).

    Raises
    ------
    ValueError
        When two blocks or two slots share a name, or a block has no slot.
    """

    def __init__(self, *blocks: str | tuple[str, tuple[str, ...]]) -> None:
        offsets: dict[str, tuple[int, int]] = {}
        names: list[str] = []
        for block in blocks:
            name, suffixes = (block, None) if isinstance(block, str) else block
            if name in offsets:
                raise ValueError(f"slot block {name!r} declared twice")
            slot_names = [name] if suffixes is None else [f"{name}_{s}" for s in suffixes]
            if not slot_names:
                raise ValueError(f"slot block {name!r} has no slot")
            offsets[name] = (len(names), len(slot_names))
            names.extend(slot_names)
        if len(set(names)) != len(names):
            raise ValueError("two slots share a name")
        self._offsets = MappingProxyType(offsets)
        self._names = tuple(names)
        self._slots = MappingProxyType({n: i for i, n in enumerate(names)})

    def offset(self, block: str) -> int:
        """The first slot of a block.

        Parameters
        ----------
        block : str
            The block's declared name.

        Returns
        -------
        int

        Raises
        ------
        KeyError
            When no block has that name.
        """
        return self._offsets[block][0]

    def width(self, block: str) -> int:
        """The number of slots of a block.

        Parameters
        ----------
        block : str
            The block's declared name.

        Returns
        -------
        int
        """
        return self._offsets[block][1]

    @property
    def blocks(self) -> tuple[str, ...]:
        """The block names in slot order."""
        return tuple(self._offsets)

    @property
    def names(self) -> tuple[str, ...]:
        """One name a slot, in slot order."""
        return self._names

    @property
    def slots(self) -> Mapping[str, int]:
        """Slot name to slot, in slot order (read-only)."""
        return self._slots

    def __len__(self) -> int:
        return len(self._names)
