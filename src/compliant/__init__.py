"""compliant: adaptive force control of robot manipulators in compliant motion.

After H. Seraji, *Adaptive Force Control in Compliant Motion*. Importing the package
imports only numpy and scipy; plotting and the command line load on use.
"""

from importlib.metadata import PackageNotFoundError, version

from ._numeric import NonFiniteError, NonFiniteInputError, NonFiniteOutputError

try:
    __version__ = version("compliant")
except PackageNotFoundError:  # pragma: no cover - run from a source tree, not installed
    __version__ = "0.0.0+unknown"
__all__ = ["NonFiniteError", "NonFiniteInputError", "NonFiniteOutputError", "__version__"]
