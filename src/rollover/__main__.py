"""``python -m rollover ...``: the same as the ``rollover`` command."""

from rollover.cli import main

if __name__ == "__main__":  # pragma: no cover
    main(prog_name="rollover")
