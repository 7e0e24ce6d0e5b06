"""``python -m rollover.cli ...``: the same as ``rollover ...``."""

from rollover.cli import main

if __name__ == "__main__":  # pragma: no cover
    main(prog_name="rollover")
