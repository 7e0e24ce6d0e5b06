"""Vehicle models: each module names its state slots once and exposes its right-hand side
``rhs(t, x, args, aux, dx)`` (``args`` a :class:`rollover.integration.records.RhsArgs`), its output slots
and its initial state.

- :mod:`~rollover.models.full_car`: the 21-state full-car model, thesis ch. 2 (also the
  integrated yaw-roll model with Euler pitch neglected, thesis 3.4, and the yaw-roll-pitch
  model of thesis 6.2 under the switching scheme);
- :mod:`~rollover.models.separated`: the yaw model and the roll model with imaginary tires
  (thesis 4.1), 15 states;
- :mod:`~rollover.models.roll_plane`: the yaw model with Rajamani's roll-plane model (15);
- :mod:`~rollover.models.tilt_table`: the full car's right-hand side with a tilt table's lip
  (SAE J2180), for ``--maneuver tilt-table``.

The command-line names, and everything else a runner or a filter needs to use a model, are
in the registry, :mod:`rollover.sim.model_specs`.
"""
