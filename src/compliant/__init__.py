"""compliant: adaptive force control of robot manipulators in compliant motion.

After H. Seraji, *Adaptive Force Control in Compliant Motion*. Importing the package
imports only numpy and scipy; plotting and the command line load on use.
"""

from ._numeric import NonFiniteInputError

__version__ = "0.1.0"
__all__ = ["NonFiniteInputError", "__version__"]
