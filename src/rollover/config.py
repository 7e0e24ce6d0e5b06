"""One way to validate a configuration file: a pydantic schema and one-line errors.

Every TOML file and settings table the library reads (a sensor config, a signal map, a sweep's
distributions, a battery's ``[mismatch]`` table ...) is checked by a :class:`ConfigModel`:
frozen, unknown keys refused, numbers strict (``true`` is not 1, ``"2"`` is not 2, NaN and
infinity are refused). :func:`config_error` turns pydantic's report into the house's one-line
error that names the file, the field and what it may be::

    settings.toml: [ensemble] members must be an integer in [1, 64], got 0
    map.toml: [signals.meas_ay]: unknown key(s) code; known: align, channel, ...

A field may say what it accepts in words, ``Field(..., json_schema_extra={"allowed": "..."})``;
otherwise the words come from its type and bounds.
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from typing import Any, Literal, TypeVar

import annotated_types
from pydantic import BaseModel, ConfigDict, ValidationError

from .errors import InputError, RolloverError

__all__ = ["ConfigModel", "config_error", "validate", "validate_record"]

M = TypeVar("M", bound=BaseModel)


class ConfigModel(BaseModel):
    """Base of the configuration schemas: frozen, no unknown keys, strict finite numbers."""

    model_config = ConfigDict(frozen=True, extra="forbid", strict=True, allow_inf_nan=False)


def validate(
    model: type[M],
    data: Any,
    source: str = "",
    error: type[RolloverError] = InputError,
    table: str = "",
) -> M:
    """``model`` validated from ``data``; a failure raises :func:`config_error`'s one line.

    Parameters
    ----------
    model : type
        The schema (a :class:`ConfigModel`).
    data : Any
        The parsed table.
    source : str, optional
        The file (or record) named first in a message.
    error : type, optional
        The error class raised (the loader's own, a :class:`RolloverError`).
    table : str, optional
        The table ``data`` sits in (``"monitor"``: fields are named ``[monitor.x] y``).

    Returns
    -------
    ConfigModel
        The validated model.
    """
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        raise config_error(exc, model, source, error, table, data) from None


def validate_record(
    model: type[BaseModel],
    record: Any,
    source: str = "",
    error: type[RolloverError] = InputError,
    table: str = "",
) -> None:
    """Check a frozen dataclass record's fields against its schema (its ``__post_init__``).

    Tuples are checked as the TOML lists they are written as.

    Parameters
    ----------
    model : type
        The schema: one field per record field.
    record : dataclass instance
        The record.
    source : str, optional
        Named first in a message.
    error : type, optional
        The error class raised.
    table : str, optional
        The table the record is written as (``"body"``: fields are named ``[body] x``).
    """
    data = {
        f.name: list(v) if isinstance(v := getattr(record, f.name), tuple) else v
        for f in dataclasses.fields(record)
        if f.name in model.model_fields
    }
    validate(model, data, source, error, table)


def config_error(
    exc: ValidationError,
    model: type[BaseModel],
    source: str = "",
    error: type[RolloverError] = InputError,
    table: str = "",
    data: Any = None,
) -> RolloverError:
    """The one-line error for a failed validation: the file, the field, what it may be.

    Parameters
    ----------
    exc : pydantic.ValidationError
        The failure.
    model : type
        The schema that was validated.
    source : str, optional
        The file (or record) named first.
    error : type, optional
        The error class to build.
    table : str, optional
        The table the validated data sits in.
    data : Any, optional
        The data validated: a message shows the whole value of the field named (pydantic
        reports the element of a list or union member that failed).

    Returns
    -------
    RolloverError
        An instance of ``error`` (not raised).
    """
    errors = exc.errors(include_url=False)
    # an unknown key first: a misspelt table also leaves a required one missing
    first = next((e for e in errors if e["type"] == "extra_forbidden"), errors[0])
    loc = tuple(first["loc"])
    # a list index names no field: the list itself is the field
    while loc and isinstance(loc[-1], int):
        loc = loc[:-1]
    head = f"{source}: " if source else ""
    kind = first["type"]
    if kind == "extra_forbidden":
        parent = loc[:-1]
        unknown = sorted(
            str(e["loc"][-1])
            for e in errors
            if e["type"] == "extra_forbidden" and tuple(e["loc"][:-1]) == parent
        )
        owner, _, _ = _field_at(model, parent)
        known = ", ".join(sorted(_keys(owner))) if owner is not None else ""
        where = _table_name(table, parent)
        where = f"{where}: " if where else ""
        return error(f"{head}{where}unknown key(s) {', '.join(unknown)}; known: {known}")
    _, info, depth = _field_at(model, loc)
    loc = loc[:depth]
    while loc and isinstance(loc[-1], int):
        loc = loc[:-1]
    value = first["input"]
    if data is not None and len(loc) < len(first["loc"]):
        value = _value_at(data, loc, value)
    where = _where(table, loc, info)
    if kind == "missing":
        return error(f"{head}{where} is required")
    if kind in ("value_error", "assertion_error"):
        reason = str(first.get("ctx", {}).get("error", first["msg"]))
        return error(f"{head}{where} {reason}" if where else f"{head}{reason}")
    if info is not None:
        allowed = _allowed(info)
    elif kind in ("model_type", "dict_type"):
        allowed = "a table"
    else:
        allowed = first["msg"].removeprefix("Input should be ")
    return error(f"{head}{where} must be {allowed}, got {_shown(value)}")


def _value_at(data: Any, loc: tuple, fallback: Any) -> Any:
    """The value at ``loc`` in the validated data (``fallback`` if it is not there)."""
    for part in loc:
        try:
            data = data[part]
        except (KeyError, IndexError, TypeError):
            return fallback
    return data


def _shown(value: Any) -> str:
    """A value as a message shows it (a table by its keys only: one line)."""
    if isinstance(value, dict):
        return "a table" if value else "an empty table"
    return repr(value)


def _unwrap(annotation: Any) -> Any:
    """The type inside ``X | None`` (the optional part says nothing about the values)."""
    if typing.get_origin(annotation) in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(annotation) if a is not type(None)]
        if len(args) == 1:
            return args[0]
    return annotation


def _is_model(annotation: Any) -> bool:
    return isinstance(annotation, type) and issubclass(annotation, BaseModel)


def _keys(model: type[BaseModel]) -> list[str]:
    return [info.alias or name for name, info in model.model_fields.items()]


def _field_at(model: type[BaseModel], loc: tuple) -> tuple[type[BaseModel] | None, Any, int]:
    """The model holding the last field of ``loc``, that field's info and the parts walked.

    The walk stops at a field that is no table or list (a union's member tags follow it).
    """
    current: Any = model
    owner: type[BaseModel] | None = model
    info = None
    depth = 0
    for part in loc:
        current = _unwrap(current)
        if _is_model(current):
            owner = current
            info = next(
                (i for n, i in current.model_fields.items() if (i.alias or n) == part),
                None,
            )
            if info is None:
                return owner, None, depth + 1
            current = info.annotation
        elif typing.get_origin(current) is dict:
            current = typing.get_args(current)[1]
            owner, info = None, None
        elif typing.get_origin(current) in (list, tuple):
            current = typing.get_args(current)[0]
        else:
            return owner, info, depth
        depth += 1
    current = _unwrap(current)
    return (current if _is_model(current) else owner), info, depth


def _table_name(table: str, path: tuple) -> str:
    parts = ([table] if table else []) + [str(p) for p in path if not isinstance(p, int)]
    return f"[{'.'.join(parts)}]" if parts else ""


def _where(table: str, loc: tuple, info: Any) -> str:
    """``[a.b] key`` for a value, ``[a.b.key]`` for a table."""
    if not loc:
        return _table_name(table, ())
    annotation = _unwrap(info.annotation) if info is not None else None
    is_table = _is_model(annotation) or typing.get_origin(annotation) is dict
    if is_table:
        return _table_name(table, loc)
    parent = _table_name(table, loc[:-1])
    return f"{parent} {loc[-1]}" if parent else str(loc[-1])


def _allowed(info: Any) -> str:
    """What a field accepts, in words: its own ``allowed`` or its type and bounds."""
    extra = info.json_schema_extra if isinstance(info.json_schema_extra, dict) else {}
    if "allowed" in extra:
        return str(extra["allowed"])
    annotation = _unwrap(info.annotation)
    if typing.get_origin(annotation) is Literal:
        return "one of " + ", ".join(repr(v) for v in typing.get_args(annotation))
    if _is_model(annotation) or typing.get_origin(annotation) is dict:
        return "a table"
    if annotation is bool:
        return "true or false"
    if annotation is str:
        return "a string"
    span = _span(info.metadata)
    if annotation is int:
        return f"an integer {span}".rstrip()
    if annotation is float:
        return f"a number {span}" if span else "a finite number"
    return "valid"


def _span(metadata: list) -> str:
    """``in [lo, hi]``, ``in (lo, hi]``, ``>= lo`` ... from a field's bounds."""
    lo, lo_closed, hi, hi_closed = -math.inf, True, math.inf, True
    for m in metadata:
        if isinstance(m, annotated_types.Ge):
            lo, lo_closed = m.ge, True
        elif isinstance(m, annotated_types.Gt):
            lo, lo_closed = m.gt, False
        elif isinstance(m, annotated_types.Le):
            hi, hi_closed = m.le, True
        elif isinstance(m, annotated_types.Lt):
            hi, hi_closed = m.lt, False
    if math.isinf(lo) and math.isinf(hi):
        return ""
    if math.isinf(hi):
        return f"{'>=' if lo_closed else '>'} {lo:g}"
    if math.isinf(lo):
        return f"{'<=' if hi_closed else '<'} {hi:g}"
    return f"in {'[' if lo_closed else '('}{lo:g}, {hi:g}{']' if hi_closed else ')'}"
