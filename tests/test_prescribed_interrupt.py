"""The prescribed-oscillation run (paper §4.2) stops on Ctrl-C as :func:`~elastoquincke.simulate` does:
it runs the same loop (``simulation._run_prebuilt``), so an interrupt gives status ``interrupted`` with
every sample taken so far."""

from __future__ import annotations

import numpy as np

from elastoquincke.numerics.prescribed import PRESCRIBED_VARIABLES, run_prescribed
from elastoquincke.theory.validation import Case

CASE = Case.table1(1)
KW = dict(n=21, dt=5e-3, t_end=1.0, eps=CASE.eps, save_every=0.05)


def test_ctrl_c_keeps_the_samples_so_far():
    seen = []

    def ctrl_c_at_third_sample(st):
        seen.append(st.t)
        if len(seen) == 3:
            raise KeyboardInterrupt  # what Ctrl-C raises inside the loop

    res = run_prescribed(CASE.delta, CASE.amplitude, CASE.sigma_i, CASE.mu, callback=ctrl_c_at_third_sample,
                         **KW)
    assert res.status == "interrupted" and not res.success
    assert res.message.startswith("interrupted at t = 0.15") and "resume" not in res.message
    ds = res.dataset
    assert ds.attrs["status"] == "interrupted"
    # the initial sample and the three taken before the interrupt, t = 0, 0.05, 0.10, 0.15
    np.testing.assert_allclose(ds["t"].values, [0.0, 0.05, 0.10, 0.15], rtol=0, atol=1e-12)
    assert res.state.t == seen[-1]
    # the same numbers as the first four samples of the uninterrupted run (the same steps: exact)
    full = run_prescribed(CASE.delta, CASE.amplitude, CASE.sigma_i, CASE.mu, **KW).dataset
    for name in PRESCRIBED_VARIABLES:
        np.testing.assert_array_equal(ds[name].values, full[name].values[:4])
    np.testing.assert_array_equal(ds["r"].values, res.state.r)
