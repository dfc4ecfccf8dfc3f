"""The default time step (issue 12.2): ``Numerics(dt=None)`` takes the scheme's own Δt
(:attr:`elastoquincke.numerics.registry.SchemeInfo.default_dt`), on the ``save_every`` grid and at most
``t_end``, and stores the value used."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

from elastoquincke import Numerics
from elastoquincke.numerics.registry import scheme_info, scheme_names


def test_each_scheme_has_its_own_default_step():
    assert Numerics().scheme == "bdf2" and Numerics().dt == 0.025
    assert Numerics(scheme="paper").dt == 5e-3  # the paper's Δt; β_p·Δt = 0.5 at β_p = 100
    assert Numerics(scheme="bdf2-adaptive").dt == 5e-3  # its first step
    for name in scheme_names():
        assert Numerics(scheme=name).dt == scheme_info(name).default_dt
    assert Numerics(dt=0.03).dt == 0.03  # a given Δt is kept as it is


def test_the_default_step_divides_save_every_and_fits_in_t_end():
    for save_every, dt in ((0.05, 0.025), (0.04, 0.02), (0.01, 0.01), (0.1, 0.025), (0.06, 0.02)):
        nm = Numerics(save_every=save_every)
        assert nm.dt == pytest.approx(dt, rel=1e-12)
        assert nm.save_stride * nm.dt == pytest.approx(save_every, rel=1e-12)
    assert Numerics(t_end=0.01).dt == 0.01 and Numerics(t_end=0.01).n_steps == 1
    short = Numerics(t_end=0.013)  # below the scheme's step: the largest divisor of save_every below t_end
    assert short.dt == pytest.approx(0.0125) and short.dt <= short.t_end
    assert Numerics().shape_stride * Numerics().dt == pytest.approx(Numerics().shape_every)


def test_replace_rederives_a_default_step_and_keeps_a_given_one():
    assert Numerics().replace(scheme="paper").dt == 5e-3  # not bdf2's 0.025: unstable for paper
    assert Numerics().replace(scheme="paper").replace(scheme="bdf2").dt == 0.025
    assert Numerics().replace(save_every=0.04).dt == pytest.approx(0.02)
    assert Numerics(dt=0.01).replace(scheme="paper").dt == 0.01
    assert Numerics().replace(dt=0.02).dt == 0.02


def test_the_value_used_is_what_is_stored():
    nm = Numerics()
    d = nm.to_dict()
    assert d["dt"] == 0.025
    assert Numerics(**d) == nm == Numerics(dt=0.025)


@pytest.mark.slow
def test_default_step_meets_the_growth_rate_target():
    # μ̄ = 635, N = 201 (benchmarks/work_precision.py: same run, same fit window 50 ≤ t ≤ 400): σ_r
    # within 0.5 % (issue 12.2) of the converged value 0.00469568 at the default Δt (measured 0.34 %)
    spec = importlib.util.spec_from_file_location(
        "work_precision", Path(__file__).resolve().parents[1] / "benchmarks" / "work_precision.py")
    wp = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(wp)
    r = wp.run("bdf2", Numerics().dt)
    assert abs(r["growth_rate"] / wp.REFERENCE["growth_rate"] - 1.0) <= 0.005
