"""`view --result` on a small file that declares gigabytes: only the needed arrays are read,
and an array declared over the limit is refused before it is decompressed (under a memory
limit, so that a regression shows as a MemoryError rather than a slow machine)."""

import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from rrr_pin import InvalidInput
from rrr_pin.viewer.playback import MAX_ARRAY_BYTES, Playback

SRC = Path(__file__).resolve().parents[1] / "src"
GIB = 2**30


def write_bomb(path: Path, big: str, size: int = GIB) -> Path:
    """A valid .npz with time, q_a, pose of 3 samples plus `big`, `size` bytes of zeros
    (deflated to about a thousandth of that)."""
    small = {"time": np.arange(3.0), "q_a": np.zeros((3, 3)), "pose": np.zeros((3, 3))}
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED, compresslevel=1) as archive:
        for key, value in small.items():
            if key != big:
                with archive.open(f"{key}.npy", "w") as file:
                    np.lib.format.write_array(file, value)
        with archive.open(f"{big}.npy", "w", force_zip64=True) as file:
            shape = (size // 8,) if big != "q_a" else (size // 24, 3)
            np.lib.format.write_array_header_1_0(file, {"descr": "<f8", "fortran_order": False,
                                                        "shape": shape})
            chunk = bytes(2**24)
            for _ in range(size // len(chunk)):
                file.write(chunk)
    return path


LOAD_UNDER_LIMIT = """
import resource, sys
resource.setrlimit(resource.RLIMIT_AS, (700 * 2**20, 700 * 2**20))
from rrr_pin.viewer.playback import Playback
from rrr_pin import InvalidInput
try:
    motion = Playback.load(sys.argv[1])
    print("loaded", len(motion.time))
except InvalidInput as exc:
    print("refused", exc)
"""


@pytest.fixture(scope="module")
def bombs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("bombs")
    return {"ignored": write_bomb(folder / "ignored.npz", "junk"),
            "needed": write_bomb(folder / "needed.npz", "q_a")}


def _load_in_subprocess(path):
    return subprocess.run([sys.executable, "-c", LOAD_UNDER_LIMIT, str(path)], check=True,
                          capture_output=True, text=True, timeout=120,
                          env={"PYTHONPATH": str(SRC), "PATH": "/usr/bin:/bin"}).stdout


def test_an_ignored_gigabyte_array_is_never_decompressed(bombs):
    assert bombs["ignored"].stat().st_size < 8 * 2**20
    assert _load_in_subprocess(bombs["ignored"]).strip() == "loaded 3"


def test_a_needed_array_over_the_limit_is_refused_before_decompressing(bombs):
    out = _load_in_subprocess(bombs["needed"])
    assert out.startswith("refused") and f"each at most {MAX_ARRAY_BYTES:,} bytes" in out
    assert "not decompressed" in out
    with pytest.raises(InvalidInput, match=r"q_a declares \(44739242, 3\) float64"):
        Playback.load(bombs["needed"])
