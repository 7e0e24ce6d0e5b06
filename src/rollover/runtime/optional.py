"""The optional packages of the extras, imported in one place with one message when absent.

The core install (``pip install rollover``) runs the simulator, the monitor and CSV logs; the
rest comes with an extra (pyproject.toml, the README's "Install"): ``logs`` (MDF, CAN traces
with a DBC, ROS 2 bags), ``parquet``, ``commonroad`` (CommonRoad's multibody model and its
parameter files), ``dask`` (a Dask cluster) or ``all``. A feature asks :func:`require` for its
package; without it the user gets one line naming the feature, the package and the install
command (a :class:`~rollover.errors.MissingExtraError`: the command line prints it as
``Error: ...`` and exits 1), never a traceback.
"""

from __future__ import annotations

import importlib
from types import ModuleType

from ..errors import MissingExtraError

# the distribution a module comes in, where the names differ (the message names what to install)
DISTRIBUTIONS = {
    "can": "python-can",
    "yaml": "pyyaml",
    "vehiclemodels": "commonroad-vehicle-models",
    "distributed": "dask[distributed]",
}


def require(module: str, *, extra: str, purpose: str) -> ModuleType:
    """Import an optional package, or refuse in one line saying which extra installs it.

    Parameters
    ----------
    module : str
        The module to import (``"asammdf"``, ``"pyarrow.parquet"``, ``"rosbags.highlevel"``).
    extra : str
        The extra of ``rollover`` that installs it (``"logs"``, ``"parquet"``, ``"commonroad"``,
        ``"dask"``).
    purpose : str
        What needs it, as the message's subject (``"reading MDF files"``).

    Returns
    -------
    module
        The imported module.

    Raises
    ------
    MissingExtraError
        The package (or one it needs) is not installed: ``PURPOSE needs PACKAGE: pip install
        "rollover[EXTRA]"``.
    """
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        top = module.split(".")[0]
        package = DISTRIBUTIONS.get(top, top)
        # a package that is installed but fails to import names its own missing dependency
        missing = getattr(exc, "name", None)
        because = "" if missing in (None, top, module) else f" (it could not import {missing})"
        raise MissingExtraError(
            f'{purpose} needs {package}{because}: pip install "rollover[{extra}]"'
        ) from None
