"""Roll-state observers and centre-of-gravity height estimation.

Every observer works sample by sample (``step(t, measurements)``) so that the streaming
monitor can drive it; :func:`rollover.estimation.runner.estimate` runs one over a whole log.
Measurements are packed in the order of :data:`rollover.estimation.signals.MEAS_NAMES`, NaN
for a sample a sensor did not deliver.
"""
