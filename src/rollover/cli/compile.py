"""``rollover compile``: every kernel the commands use, compiled once into numba's cache."""

from __future__ import annotations

import click

from .. import names as builtin
from ._common import console, echo_json, err_console, fail, user_errors


@click.command("compile")
@click.option(
    "--only",
    "names",
    multiple=True,
    type=click.Choice(builtin.KERNEL_GROUPS),
    help="Compile only this kernel group (repeatable); every group by default.",
)
@click.option(
    "--json",
    "as_json",
    is_flag=True,
    help="Print one object: groups (group, what, time_s, compiled, from_cache), total_s, cache_dir.",
)
def compile_cmd(names, as_json) -> None:
    """Compile every kernel the commands use into numba's cache, once (a few minutes).

    Optional: without it each command compiles what it needs on its first call. Afterwards no
    command compiles anything, in any process that shares the cache: the package's
    __pycache__ folders, NUMBA_CACHE_DIR when set, or numba's per-user cache where the
    package is read-only (docs/architecture.md, "Compiled kernels"). One line a group on
    stderr: its time, the kernels compiled and those already in the cache.
    """
    import time

    from rich.progress import Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

    from ..jobs.precompile import cache_location, compile_kernels

    start = time.perf_counter()
    columns = (SpinnerColumn(), TextColumn("{task.description}"), TimeElapsedColumn())
    try:
        with Progress(*columns, console=err_console, transient=True) as bar:
            task = bar.add_task("compiling", total=None)

            def progress(name: str, record: dict | None) -> None:
                if record is None:
                    bar.update(task, description=f"compiling {name}")
                    return
                bar.console.print(
                    f"{record['group']:<12} {record['seconds']:6.1f} s  {record['compiled']:3d} compiled, "
                    f"{record['from_cache']:3d} from the cache  ({record['what']})",
                    highlight=False,
                    markup=False,
                    soft_wrap=True,  # one line a group, whatever the width
                )

            records = compile_kernels(names or None, progress=progress)
    except user_errors() as exc:
        fail(exc)
    total = time.perf_counter() - start
    cache = cache_location()
    if cache.startswith("none"):
        click.echo(
            "warning: no writable numba cache folder: nothing was kept for the next process "
            "(set NUMBA_CACHE_DIR to a writable folder)",
            err=True,
        )
    if as_json:
        groups = [
            {
                "group": r["group"],
                "what": r["what"],
                "time_s": r["seconds"],
                "compiled": r["compiled"],
                "from_cache": r["from_cache"],
            }
            for r in records
        ]
        echo_json({"groups": groups, "total_s": total, "cache_dir": cache})
        return
    compiled = sum(r["compiled"] for r in records)
    console().print(
        f"{len(records)} kernel groups in {total:.1f} s ({compiled} kernels compiled); cache: {cache}",
        highlight=False,
        markup=False,
    )
