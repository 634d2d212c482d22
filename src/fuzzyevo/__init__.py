"""fuzzyevo: evolve fuzzy behavior-coordination controllers with grammatical evolution."""

from importlib.metadata import PackageNotFoundError, version

# The sensor table installs the named variables that the ruleset parser knows by
# default (fuzzyevo.fuzzy.catalog.catalog); the fuzzy layer itself imports no world.
import fuzzyevo.world.sensors  # noqa: F401

try:
    __version__ = version("fuzzyevo")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0"

__all__ = ["__version__"]
