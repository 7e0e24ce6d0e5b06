"""Figures, one module a subject; the compute modules draw nothing.

- :mod:`~rollover.plotting.runs`: a simulated run (``rollover simulate --plot``);
- :mod:`~rollover.plotting.monitor`: the main job's ``monitor.png`` (``rollover run``);
- :mod:`~rollover.plotting.battery`: a scenario battery's figures (``rollover evaluate``);
- :mod:`~rollover.plotting.sweep`: the rollover envelope (``rollover sweep``);
- :mod:`~rollover.plotting.cases`: thesis Cases I-V (``rollover cases``);
- :mod:`~rollover.plotting.analysis`: model comparison, switching error, Lyapunov check;
- :mod:`~rollover.plotting.standards`: the test procedures' figures (``rollover test``);
- :mod:`~rollover.plotting.report`: the vehicle report's HTML page (``rollover report``).

No module here chooses a matplotlib backend: the ``rollover`` command does (Agg unless
``MPLBACKEND`` names another), and so do the scripts under ``tools/``; a program that
imports the library keeps its own.
"""
