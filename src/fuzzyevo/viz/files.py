"""Output files of the viewers: checked before any work, written whole or not at all."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path

from fuzzyevo.errors import FuzzyevoError


def check_output(path: str | Path, argument: str, suffixes: Sequence[str]) -> Path:
    """``path`` as a Path if it can be written and ends in one of ``suffixes``; else
    one line naming ``argument``."""
    target = Path(path)
    if target.suffix.lower() not in suffixes:
        raise FuzzyevoError(
            f"{argument}: {path}: unsupported format {target.suffix or '(none)'!r} "
            f"(use {', '.join(suffixes)})"
        )
    if target.is_dir():
        raise FuzzyevoError(f"{argument}: {path}: is a directory, not a file")
    if not target.parent.is_dir():
        raise FuzzyevoError(f"{argument}: {path}: no such directory {target.parent}")
    return target


def write_via_temporary(path: Path, argument: str, write: Callable[[Path], object]) -> None:
    """``write(temporary)`` beside ``path``, then renamed onto it: the whole file or
    nothing. The temporary keeps the suffix (writers pick the format by it)."""
    handle, name = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix, dir=path.parent)
    os.close(handle)
    temporary = Path(name)
    mask = os.umask(0)
    os.umask(mask)
    os.chmod(temporary, 0o666 & ~mask)  # as an ordinary new file (mkstemp makes it 0600)
    try:
        write(temporary)
        temporary.replace(path)
    except OSError as error:
        raise FuzzyevoError(f"{argument}: {path}: cannot write ({error.strerror})") from None
    finally:
        temporary.unlink(missing_ok=True)
