"""The final file of a run written from memory (issue 12.1, start-up) is the file that merging its parts
gives: the same groups, variables, dimensions, chunks, attributes (in order) and values, bit for bit.

``NetCDFWriter.finish`` writes the file from the pieces it kept in memory while the run's parts stay
under ``io.KEEP_LIMIT_BYTES``; with the limit below zero nothing is kept and every run goes through
``merge_parts`` as before. Each case runs once each way and compares the two files object by object
(``wall_time_s`` aside, the wall time of a run: only its place among the attributes).
"""

from __future__ import annotations

import h5py
import numpy as np
import pytest

from elastoquincke import Numerics, Params, simulate
from elastoquincke import io as eio
from elastoquincke.io import open_run, parts_dir

P = Params(E=1.5, mu=1000, alpha=0.3)
NM = Numerics(n=31, dt=5e-3, t_end=1.5, save_every=0.05, shape_every=0.5, eps_P=0.05)


def _value(f: h5py.File, v):
    """An attribute or element in comparable form: references as the names they point to, arrays as
    (dtype, shape, bytes), floats by their bits."""
    if isinstance(v, h5py.Reference):
        return ("ref", f[v].name)
    if isinstance(v, np.ndarray) and v.dtype.names:  # REFERENCE_LIST of a dimension scale
        return tuple(tuple(_value(f, row[n]) for n in v.dtype.names) for row in v.ravel())
    if isinstance(v, np.void) and v.dtype.names:
        return tuple(_value(f, v[n]) for n in v.dtype.names)
    if isinstance(v, np.ndarray) and v.dtype == object:
        return tuple(_value(f, x) for x in v.ravel())
    if isinstance(v, np.ndarray):
        return ("array", v.dtype.str, v.shape, v.tobytes())
    if isinstance(v, float):
        return ("float", np.float64(v).tobytes())
    return (type(v).__name__, v)


def _content(path) -> dict:
    """Every object of an HDF5 file, in the file's order: kind, dtype, shape, chunks, maxshape, values
    and attributes (in order; of wall_time_s only its place)."""
    out = {}
    with h5py.File(path, "r") as f:
        def attrs(obj):  # wall_time_s: its place, not its value
            return [(k, None if k == "wall_time_s" else _value(f, obj.attrs[k])) for k in obj.attrs]

        def visit(name, obj):
            if isinstance(obj, h5py.Dataset):
                data = obj[()]
                values = (tuple(np.ravel(data).tolist()) if data.dtype == object
                          else np.ascontiguousarray(data).tobytes())
                out[obj.name] = ("dataset", obj.dtype.str, obj.shape, obj.chunks, obj.maxshape, values,
                                 attrs(obj))
            else:
                out[obj.name] = ("group", attrs(obj))

        out["/"] = ("group", attrs(f))
        f.visititems(visit)
    return out


def _both_ways(tmp_path, monkeypatch, params, numerics, *, limit=None, **kwargs):
    """Run the case with the final file written from memory (or with ``limit`` as the memory limit)
    and through the merge of its parts; return both files and the number of merges each made."""
    merges = []
    real_merge = eio.merge_parts
    monkeypatch.setattr(eio, "merge_parts", lambda *a, **k: merges.append(1) or real_merge(*a, **k))
    paths = []
    counts = []
    for way, keep in (("memory", eio.KEEP_LIMIT_BYTES if limit is None else limit), ("merge", -1)):
        monkeypatch.setattr(eio, "KEEP_LIMIT_BYTES", keep)
        out = tmp_path / f"{way}.nc"
        merges.clear()
        r = simulate(params, numerics, out=out, **kwargs)
        assert out.exists() and not parts_dir(out).exists()
        paths.append((out, r))
        counts.append(len(merges))
    return paths, counts


def _assert_same_file(a, b):
    ca, cb = _content(a), _content(b)
    assert list(ca) == list(cb)
    for key in ca:
        assert ca[key] == cb[key], key


@pytest.mark.parametrize(
    ("params", "numerics", "kwargs"),
    [
        # a part at every shape sample (checkpoint_every=0): the file from four pieces
        (P, NM, {"checkpoint_every": 0.0}),
        # the usual short run: the part of t = 0 and what follows it
        (P, NM, {}),
        # the lone sphere (no shapes), the 3D model (shapes with x, y, z; the 3D checkpoint)
        (Params(E=1.5, mu=1000, alpha=0.3, filament=False), NM, {}),
        (Params(E=1.5, mu=1000, alpha=0.3, motion="3d"), NM.replace(n=21, t_end=1.0), {}),
        # an interrupted run (the wall-time limit at the first shape sample)
        (P, NM, {"stop_wall_time": 0.0}),
    ],
    ids=["every-shape", "default", "no-filament", "3d", "interrupted"],
)
def test_the_file_written_from_memory_is_the_merged_file(tmp_path, monkeypatch, params, numerics, kwargs):
    ((mem, r_mem), (merged, r_merged)), counts = _both_ways(tmp_path, monkeypatch, params, numerics,
                                                            **kwargs)
    assert counts == [0, 1]  # from memory, then through the merge
    _assert_same_file(mem, merged)
    assert r_mem.status == r_merged.status and r_mem.message == r_merged.message
    # the Result built from the kept pieces is the file's content
    ds = open_run(mem)
    assert set(r_mem.dataset.variables) == set(ds.variables)
    for name in ds.variables:
        np.testing.assert_array_equal(r_mem.dataset[name].values, ds[name].values, err_msg=name)
    assert set(r_mem.dataset.attrs) == set(ds.attrs)


def test_a_run_that_outgrows_the_memory_limit_is_merged_from_its_parts(tmp_path, monkeypatch):
    """The pieces of the first parts fit under the limit, the later ones do not: the run drops what it
    kept and its file is merged from the parts, the same file as with nothing kept."""
    one_shape = NM.n * 2 * 8  # bytes of one saved shape (N × 2 floats)
    ((crossed, _), (merged, _)), counts = _both_ways(tmp_path, monkeypatch, P, NM, limit=5 * one_shape,
                                                     checkpoint_every=0.0)
    assert counts == [1, 1]
    _assert_same_file(crossed, merged)
