"""Tables, sensor logs and their plausibility, and the loggers' file formats."""
