"""Arrays: float64, C-contiguous, consistent lengths, and nothing kept alive once the
Results are dropped."""

import ctypes
import gc
import weakref

import numpy as np

import railimpact as ri


def _heap_in_use() -> int:
    """Bytes malloc holds for live allocations (glibc mallinfo2: small chunks in every arena
    plus mmap'd blocks). Unlike the RSS it does not move when the allocator keeps freed
    memory in its per-thread arenas (each run's worker thread allocates in one)."""
    libc = ctypes.CDLL("libc.so.6")

    class MallInfo2(ctypes.Structure):
        _fields_ = [
            (n, ctypes.c_size_t)
            for n in ("arena", "ordblks", "smblks", "hblks", "hblkhd", "usmblks",
                      "fsmblks", "uordblks", "fordblks", "keepcost")
        ]

    libc.mallinfo2.restype = MallInfo2
    m = libc.mallinfo2()
    return m.uordblks + m.hblkhd


def test_history_arrays(quick):
    res = ri.run(quick, contact="both")
    for name, m in res.models.items():
        cols = m.history
        n = len(m.time_s)
        assert n > 5000
        for c in cols.columns:
            a = cols[c]
            assert isinstance(a, np.ndarray) and a.dtype == np.float64, c
            assert a.flags["C_CONTIGUOUS"] and a.ndim == 1 and len(a) == n, c
            # eq. 14 is a central difference: undefined (NaN) at the first and last sample.
            inner = a[1:-1] if c == "eq14_force_n" else a
            assert np.all(np.isfinite(inner)), c
        # Uniform time step, as the scenario set it.
        dt = np.diff(m.time_s)
        assert np.allclose(dt, res.time_step_s, rtol=1e-9, atol=0), name
        # The spectra: one value per band, bands ascending, levels finite.
        sp = m.spectra
        assert sp.rows == len(sp.band_centre_hz) >= 20
        assert np.all(np.diff(sp.exact_centre_hz) > 0)
        for c in sp.columns:
            assert sp[c].dtype == np.float64 and sp[c].flags["C_CONTIGUOUS"]
        # Overall level = energetic sum of the band levels (dB re the same reference).
        total = 10 * np.log10(np.sum(10 ** (sp.force_db / 10)))
        assert abs(total - m.overall_force_db) < 1e-9
    assert "contact_area_m2" in res.models["nonhertz"].history
    assert "contact_area_m2" not in res.models["hertz"].history


def test_noise_tables_and_passby():
    res = ri.run(contact="hertz")
    m = res.models["hertz"]
    sp = m.sound_power
    assert sp is not None and sp.rows == len(sp.band_centre_hz)
    # Track = rail + sleepers, per band (levels re 1e-12 W).
    track = 10 * np.log10(10 ** (sp.rail_db / 10) + 10 ** (sp.sleeper_db / 10))
    assert np.allclose(track, sp.track_db, rtol=0, atol=1e-9)
    assert np.allclose(sp.rail_db, 10 * np.log10(sp.rail_w / 1e-12), atol=1e-9)
    p = res.passby
    assert p is not None and p.rows == len(p.time_s) > 100
    assert np.all(np.diff(p.time_s) > 0)
    lp = p["hertz_lpaf_db"]
    # L_AFmax is the maximum of L_pAF(t).
    assert abs(lp.max() - res.passby_levels["hertz"]["lafmax_db"]) < 1e-9
    # The rolling-noise baseline (no flat) is keyed like the models; the flat raises the
    # peak force and the pass-by exposure above it.
    b = res.baseline["hertz"]
    assert b.metrics["peak_contact_force_n"] < m.metrics["peak_contact_force_n"]
    assert res.passby_levels["baseline_hertz"]["sel_db"] < res.passby_levels["hertz"]["sel_db"]
    assert "baseline_hertz_lpaf_db" in p
    # The flexible wheel (default): the wheel and wheel + track, whose exposures add up.
    lv = res.passby_levels["hertz"]
    e = lambda db: 10 ** (db / 10)
    assert abs(e(lv["sel_db"]) + e(lv["wheel_sel_db"]) - e(lv["total_sel_db"])) < 1e-9 * e(lv["total_sel_db"])
    assert abs(p["hertz_total_lpaf_db"].max() - lv["total_lafmax_db"]) < 1e-9
    assert "baseline_hertz_wheel_lpaf_db" in p


def test_no_copies_kept_alive(quick):
    res = ri.run(quick, contact="hertz")
    refs = [weakref.ref(res.models["hertz"].history[c]) for c in res.models["hertz"].history]
    refs.append(weakref.ref(res.models["hertz"].spectra["force_db"]))
    del res
    gc.collect()
    assert all(r() is None for r in refs), "arrays outlive their Results"


def test_memory_flat_over_50_runs(quick):
    res = ri.run(quick, contact="hertz")
    per_run = sum(res.models["hertz"].history[c].nbytes for c in res.models["hertz"].history)
    del res
    for _ in range(3):  # warm-up: allocator pools, caches
        ri.run(quick, contact="hertz")
    gc.collect()
    before = _heap_in_use()
    for _ in range(50):
        r = ri.run(quick, contact="hertz")
        del r
    gc.collect()
    growth = _heap_in_use() - before
    # Arrays kept alive by any run would hold 50 x per_run (24 MB) more at the end.
    print(f"heap in use {growth / 1e6:+.2f} MB after 50 runs ({per_run / 1e6:.2f} MB of arrays per run)")
    assert growth < 2 * per_run, f"heap grew {growth / 1e6:.1f} MB over 50 runs"
