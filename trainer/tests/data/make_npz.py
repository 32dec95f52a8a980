"""Regenerates the NumPy fixtures read by `trainer/src/formats/npz.rs` tests.

Run from anywhere: `python3 trainer/tests/data/make_npz.py` (needs numpy). The tests
themselves never run Python; they read the files this script leaves beside it.

`make_npz.py --check FILE.npz` instead checks that NumPy reads an archive written by the
Rust side (the ignored test `npz::tests::write_for_numpy`) as the same arrays, and that
each member is byte-for-byte what `np.save` writes.
"""

import io
import sys
import zipfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent


def demo_arrays():
    return {
        "obs": (np.arange(20, dtype=np.float32) * 0.5 - 3.0).reshape(5, 4),
        "acts": np.array([0, 1, 2, 1, -1], dtype=np.int64),
        "dones": np.array([False, False, True, False, True]),
        "returns": np.array([1.0 / 3.0, -2.5e10], dtype=np.float64),
    }


def main():
    np.savez(HERE / "numpy_savez.npz", **demo_arrays())
    np.savez_compressed(HERE / "numpy_savez_compressed.npz", **demo_arrays())
    np.save(HERE / "numpy_big_endian_i8.npy", np.array([[0, 1, 2], [3, 4, -5]], dtype=">i8"))
    np.save(HERE / "numpy_i4.npy", np.array([7, -8, 9], dtype=np.int32))
    # Transposing a C-order array gives a Fortran-order one, which np.save keeps as such.
    np.save(HERE / "numpy_fortran.npy", np.arange(6, dtype=np.float32).reshape(2, 3).T)


def check(path):
    want = demo_arrays()
    with np.load(path) as got:
        assert sorted(got.files) == sorted(want), got.files
        for name, array in want.items():
            assert got[name].dtype == array.dtype, (name, got[name].dtype)
            assert got[name].shape == array.shape, (name, got[name].shape)
            assert np.array_equal(got[name], array), name
    with zipfile.ZipFile(path) as z:
        for name, array in want.items():
            buf = io.BytesIO()
            np.save(buf, array)
            assert z.read(name + ".npy") == buf.getvalue(), name + ": bytes differ from np.save"
    print(f"{path}: numpy reads {sorted(want)} correctly; members match np.save byte for byte")


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "--check":
        check(sys.argv[2])
    else:
        main()
