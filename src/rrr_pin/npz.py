"""Result files (.npz): written atomically, read back with a named error for any damage.

numpy's own reader lets a damaged archive surface as a zlib, zipfile or NotImplementedError
from deep inside, and answers an object array with advice to load it unsafely; `load_arrays`
turns every such failure into one `InvalidInput` that says what the file should hold.
`save_arrays` writes through `atomic.write_atomic` (temporary file, fsync, rename, fsync of
the folder), so an interrupted run never leaves half a file under the final name.
"""

from __future__ import annotations

import zipfile
import zlib
from pathlib import Path

import numpy as np

from .atomic import write_atomic
from .errors import InvalidInput

_DAMAGE = (OSError, EOFError, ValueError, KeyError, NotImplementedError, zipfile.BadZipFile,
           zlib.error)
"""What numpy, zipfile and zlib raise on a truncated, garbled or foreign file."""


def load_arrays(path: str | Path, required: tuple[str, ...], name: str = "result") -> dict:
    """Return every array of the .npz file at `path`, by name (fresh in-memory arrays).

    Args:
        path: the file.
        required: array names the file must hold.
        name: what the file is, for the message (e.g. "result").

    Raises:
        InvalidInput: the file is missing, not a readable .npz archive, holds object arrays
            (never loaded: unpickling can run code) or lacks one of `required`.
    """
    path = Path(path)
    expected = f"an .npz file with the arrays {', '.join(required)}"
    if not path.is_file():
        raise InvalidInput(name, str(path), f"an existing file ({expected})")
    try:
        with np.load(path, allow_pickle=False) as archive:
            arrays = {key: archive[key] for key in archive.files}
    except _DAMAGE as exc:
        reason = ("it holds object arrays, which are not loaded" if "pickle" in str(exc)
                  else f"it is damaged or not an .npz archive: {type(exc).__name__}")
        raise InvalidInput(name, str(path), f"{expected} ({reason})") from None
    missing = [key for key in required if key not in arrays]
    if missing:
        raise InvalidInput(name, str(path), f"{expected} (missing {', '.join(missing)})")
    return arrays


def save_arrays(path: str | Path, arrays: dict, compressed: bool = True) -> Path:
    """Write `arrays` (name -> array) to the .npz file `path` atomically; return `path`.

    The name is kept as given (numpy would append ".npz" to a name without it).
    """
    save = np.savez_compressed if compressed else np.savez
    return write_atomic(path, lambda file: save(file, **arrays))
