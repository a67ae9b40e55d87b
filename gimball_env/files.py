"""Writing result files so that a kill at any instant leaves the old file or the new one.

Every file a tool writes as a result -- models, statistics, configs, sweep
tables -- goes through :func:`atomic_write`: the content is written to a
temporary file in the same folder, flushed to disk, and renamed over the
target with :func:`os.replace` (atomic on POSIX and Windows). An exception,
a signal or a full disk while writing leaves the target as it was and removes
the temporary file; only SIGKILL or a power cut can leave a stray
``.<name>.<pid>.tmp`` behind, never a half-written target.
"""

from __future__ import annotations

import contextlib
import os
from pathlib import Path
from typing import BinaryIO, Callable


def atomic_write(path, write: Callable[[BinaryIO], None]) -> Path:
    """Call ``write(f)`` on a temporary binary file, then rename it to ``path``."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with open(tmp, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        raise
    return path


def atomic_write_text(path, text: str) -> Path:
    return atomic_write(path, lambda f: f.write(text.encode("utf-8")))


def write_report(path, lines) -> str:
    """A results table (markdown ``lines``): printed, and written atomically to ``path``."""
    import sys

    text = "\n".join(lines) + "\n"
    print(text)
    atomic_write_text(path, text)
    print(f"wrote {path}", file=sys.stderr)
    return text
