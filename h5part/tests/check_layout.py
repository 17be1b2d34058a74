"""Check with h5py that an H5Part file has the layout ParaView's H5Part reader expects.

The test writes x[i] = 0.5 i + k at step k, TimeValue = 0.25 k, phase = i % 3, id = i.
"""
import sys

import h5py
import numpy as np

path = sys.argv[1]
with h5py.File(path, "r") as f:
    names = sorted(f.keys())
    assert all(n.startswith("Step#") for n in names), names
    steps = sorted(int(n[5:]) for n in names)
    assert steps == [0, 1, 2, 10], steps
    assert int(f.attrs["dimension"]) == 2
    assert [s.decode() if isinstance(s, bytes) else s for s in f.attrs["phase_names"]] == ["gas", "liquid", "wall"]
    for k in steps:
        g = f[f"Step#{k}"]
        t = g.attrs["TimeValue"]
        # A native double scalar, not a length-1 array.
        assert isinstance(t, np.float64) and np.shape(t) == (), (type(t), np.shape(t))
        assert t == 0.25 * k
        assert int(g.attrs["Step"]) == 100 * k
        lengths = set()
        for name, ds in g.items():
            assert isinstance(ds, h5py.Dataset), name
            assert ds.ndim == 1, (name, ds.shape)
            assert ds.dtype.kind in "fiu", (name, ds.dtype)
            lengths.add(ds.shape[0])
        assert lengths == {1000}, lengths
        assert g["x"].dtype == np.float64 and g["phase"].dtype == np.uint8 and g["id"].dtype == np.uint64
        i = np.arange(1000)
        assert np.array_equal(g["x"][:], 0.5 * i + k)
        assert np.array_equal(g["phase"][:], i % 3)
        assert np.array_equal(g["id"][:], i)
print(f"layout ok: {len(steps)} steps")
