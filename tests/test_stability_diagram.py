"""Simulation points of the bifurcation diagram (elastoquincke.stability.diagram) go through
``elastoquincke.simulate`` and the shared classifier of ``elastoquincke.analysis``."""

from __future__ import annotations

import pytest

from elastoquincke import Numerics, Params, simulate
from elastoquincke.stability import diagram


@pytest.mark.parametrize(("mu", "regime"), [(400.0, "stationary"), (1000.0, "oscillating")])
def test_simulation_point_is_the_summary_of_a_simulate_run(mu, regime):
    # coarse N = 21, the paper scheme at dt = 5e-3, t = 300: at E = 1.5 these two runs are decided (as
    # in the fast Fig. 6 of docs/figures.md, bdf2 at dt = 0.01): mu = 400 decays, mu = 1000 is on its
    # limit cycle (measured)
    pt = diagram.simulate_point(1.5, 0.3, mu, n=21, dt=5e-3, t_end=300.0, save_every=0.05)
    assert pt["regime"] == regime
    ref = simulate(Params(E=1.5, mu=mu, alpha=0.3),
                   Numerics(n=21, dt=5e-3, t_end=300.0, save_every=0.05, shape_every=300.0, scheme="paper"))
    s = ref.summary()
    assert pt["regime"] == s["regime"]
    # the same run, the same numbers (exactly: one code path)
    key = "omega_amplitude" if regime == "oscillating" else "omega_mean"
    assert pt["omega"] == abs(s[key])
    assert pt["state"].t == pytest.approx(300.0)
