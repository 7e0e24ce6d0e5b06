"""The prose of the generated docs pages: Markdown templates the report scripts fill.

The report scripts of ``tools/docs`` compute their figures, format the numbers and the tables
generated from data, and hand them to :func:`fill` with the name of a template:
``templates/<page>/<part>.md`` beside this file, the prose of (a part of) ``docs/<page>.md``
with ``${name}`` placeholders. A template is filled with :class:`string.Template`'s
substitution, restricted to the braced form: ``${name}`` is a placeholder, ``$$`` a literal
``$``, and any other ``$`` an error. The text is the file's, less the one newline it ends
with (so a template that ends a section without a newline still ends its file with one).

:func:`fill` raises :class:`TemplateError` on a placeholder left unfilled, on a figure given
that the template does not use, and on a figure that is a ``float`` (a number must be
formatted by the script, which says how many digits); its values are ``str`` or ``int``.
tests/test_doc_templates.py checks that each call's keywords are its template's placeholders
and that the committed pages carry each template's static text.
"""

from __future__ import annotations

import re
import string
from pathlib import Path

TEMPLATES = Path(__file__).resolve().parent / "templates"


class TemplateError(ValueError):
    """A template and the figures given to it do not match."""


class _Braced(string.Template):
    # ${name} only: a bare $name or a lone $ is invalid, $$ is a literal $
    pattern = r"""
    \$(?:
      (?P<escaped>\$) |
      \{(?P<braced>[_a-z][_a-z0-9]*)\} |
      (?P<named>(?!x)x) |
      (?P<invalid>)
    )
    """
    flags = re.VERBOSE  # the names are lower case: no re.IGNORECASE


def path(name: str) -> Path:
    """The file of template ``name`` (``"estimation/cg_method"``: ``templates/estimation/cg_method.md``).

    Parameters
    ----------
    name : str
        ``<page>/<part>``, without the ``.md``.

    Returns
    -------
    Path
    """
    return TEMPLATES / f"{name}.md"


def text(name: str) -> str:
    """Template ``name``'s text: its file's, less the newline the file ends with.

    Parameters
    ----------
    name : str
        As :func:`path`.

    Returns
    -------
    str
    """
    raw = path(name).read_text(encoding="utf-8")
    if not raw.endswith("\n"):
        raise TemplateError(f"{path(name)}: a template file ends with a newline")
    return raw[:-1]


def _template(name: str) -> _Braced:
    tpl = _Braced(text(name))
    for m in tpl.pattern.finditer(tpl.template):
        if m.group("invalid") is not None:
            line = tpl.template.count("\n", 0, m.start()) + 1
            raise TemplateError(f"{path(name)}:{line}: a $ that is not ${{name}} or $$")
    return tpl


def placeholders(name: str) -> set[str]:
    """The names of template ``name``'s placeholders.

    Parameters
    ----------
    name : str
        As :func:`path`.

    Returns
    -------
    set of str
    """
    return set(_template(name).get_identifiers())


def static_parts(name: str) -> list[str]:
    """Template ``name``'s text between its placeholders (``$$`` read as ``$``), in order.

    Parameters
    ----------
    name : str
        As :func:`path`.

    Returns
    -------
    list of str
        The pieces of prose a page rendered from it carries, in that order.
    """
    tpl = _template(name)
    parts, pos = [], 0
    for m in tpl.pattern.finditer(tpl.template):
        if m.group("braced") is not None:
            parts.append(tpl.template[pos : m.start()])
            pos = m.end()
    parts.append(tpl.template[pos:])
    return [p.replace("$$", "$") for p in parts]


def fill(name: str, **figures: str | int) -> str:
    """Template ``name`` with its placeholders replaced by ``figures``.

    Parameters
    ----------
    name : str
        As :func:`path`.
    **figures : str or int
        One value for each placeholder, already formatted (an ``int`` is written as ``str``
        writes it).

    Returns
    -------
    str

    Raises
    ------
    TemplateError
        A placeholder without a figure, a figure without a placeholder, or a ``float`` (or any
        other type) given.
    """
    tpl = _template(name)
    wanted = set(tpl.get_identifiers())
    missing, unused = sorted(wanted - set(figures)), sorted(set(figures) - wanted)
    if missing or unused:
        raise TemplateError(
            f"template {name!r} ({path(name)}): "
            + "; ".join(
                part
                for part in (
                    f"placeholders left unfilled: {', '.join(missing)}" if missing else "",
                    f"figures the template does not use: {', '.join(unused)}" if unused else "",
                )
                if part
            )
        )
    wrong = sorted(k for k, v in figures.items() if not isinstance(v, str | int) or isinstance(v, bool))
    if wrong:
        raise TemplateError(
            f"template {name!r}: figures must be formatted strings (or ints): {', '.join(wrong)}"
        )
    return tpl.substitute({k: str(v) for k, v in figures.items()})
