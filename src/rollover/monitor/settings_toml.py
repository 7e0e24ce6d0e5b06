"""Settings records as TOML tables: how a monitor settings record is checked and written.

A record is validated field by field as the TOML table it is written as, against its pydantic
schema (:func:`_check`, :func:`_record_from`: unknown keys named first, absent keys at their
defaults); :func:`_plain` gives the TOML-writable copy and :class:`Table` the read-only,
hashable mapping a frozen record holds. The records are in :mod:`rollover.monitor.nested_settings`
and :mod:`rollover.monitor.settings`.
"""

from __future__ import annotations

import functools
from collections.abc import Iterator, Mapping
from dataclasses import MISSING, fields
from typing import Any

from pydantic import Field

from ..config import ConfigModel, validate
from .status import MonitorError


class Table(Mapping):
    """A read-only, hashable mapping (a settings record stays frozen and hashable).

    Parameters
    ----------
    data : Mapping, optional
        The entries.
    """

    def __init__(self, data: Mapping | None = None):
        self._data = dict(data or {})

    def __getitem__(self, key):
        return self._data[key]

    def __iter__(self) -> Iterator:
        return iter(self._data)

    def __len__(self) -> int:
        return len(self._data)

    def __hash__(self) -> int:
        return hash(tuple(sorted(self._data.items())))

    def __repr__(self) -> str:
        return repr(self._data)


def _in(lo: float, hi: float, lo_closed: bool = False) -> Any:
    """A number in (lo, hi] ([lo, hi] if lo_closed)."""
    return Field(ge=lo, le=hi) if lo_closed else Field(gt=lo, le=hi)


def _check(schema: type[ConfigModel], record: Any, table: str) -> None:
    """Validate a record's fields (as the TOML table they are written as) against its schema."""
    data = {name: _plain(getattr(record, name)) for name in schema.model_fields}
    validate(schema, data, "", MonitorError, table)


@functools.cache
def _defaults(cls: type) -> dict[str, Any]:
    """A record's default fields as a TOML table."""
    return {
        f.name: _plain(f.default if f.default is not MISSING else f.default_factory()) for f in fields(cls)
    }


def _record_from(cls: type, schema: type[ConfigModel], table: str, data: Any) -> Any:
    """A record from a record or a table; unknown keys named first, absent keys at their defaults."""
    if isinstance(data, cls):
        return data
    if isinstance(data, Mapping):
        # checked whole first: an unknown key would otherwise be a TypeError of the record
        validate(schema, {**_defaults(cls), **_plain(data)}, "", MonitorError, table)
        return cls(**dict(data))
    return validate(schema, data, "", MonitorError, table)  # not a table: its error


def _plain(value):
    """A TOML-writable copy: records and tables as dicts, tuples as lists."""
    if isinstance(value, Mapping):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (tuple, list)):
        return [_plain(v) for v in value]
    if hasattr(value, "__dataclass_fields__"):
        return {f.name: _plain(getattr(value, f.name)) for f in fields(value)}
    return value
