"""fuzzyevo: evolve fuzzy behavior-coordination controllers with grammatical evolution."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("fuzzyevo")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0"

__all__ = ["__version__"]
