"""Bad input gets a clear error naming the parameter, its value and the allowed range."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from elastoquincke import Numerics, ParameterError, Params, load_toml


@pytest.mark.parametrize(
    "kwargs, words",
    [
        (dict(alpha=-0.3), ["alpha", "-0.3", "> 0"]),
        (dict(alpha=0.0), ["alpha", "> 0"]),
        (dict(eps=0.7), ["eps", "0.7", "c = 1 + 2 log(eps) < 0"]),
        (dict(eps=0.0), ["eps", "> 0"]),
        (dict(mu=float("nan")), ["mu", "finite"]),
        (dict(E=float("inf")), ["E", "finite"]),
        (dict(E=-1.0), ["E", ">= 0"]),
        (dict(E=1e300), ["E (field strength", "<= 10000", "1e+300"]),
        (dict(E=1e308), ["E (field strength", "<= 10000"]),
        (dict(mu="600"), ["mu", "real number"]),
        (dict(S=1.0), ["S", "differ from 1"]),
        (dict(beta_p=-1.0), ["beta_p", ">= 0"]),
    ],
)
def test_params_errors_name_parameter_and_range(kwargs, words):
    base = dict(E=1.5, mu=635.0, alpha=0.3)
    base.update(kwargs)
    with pytest.raises(ParameterError) as info:
        Params(**base)
    for w in words:
        assert w in str(info.value)


@pytest.mark.parametrize(
    "kwargs, words",
    [
        (dict(n=5), ["n", ">= 9", "stencils", "5"]),
        (dict(n=20.5), ["n", "integer"]),
        (dict(dt=0.0), ["dt", "> 0"]),
        (dict(dt=-1e-3), ["dt", "> 0"]),
        (dict(t_end=float("nan")), ["t_end", "finite"]),
        (dict(scheme="rk4"), ["scheme", "rk4"]),
        (dict(dt=10.0, t_end=1.0), ["dt", "t_end"]),
    ],
)
def test_numerics_errors(kwargs, words):
    with pytest.raises(ParameterError) as info:
        Numerics(**kwargs)
    for w in words:
        assert w in str(info.value)


def test_parameter_error_is_value_error():
    assert issubclass(ParameterError, ValueError)


def test_derived_groups():
    p = Params(E=1.5, mu=635, alpha=0.3)
    assert p.kappa == pytest.approx((2 + 2.3e-7) / 2.84)  # eq. kappa
    assert p.c == pytest.approx(1 + 2 * math.log(0.01))  # eq. c
    assert p.eta == pytest.approx(0.3**3 * 635)  # eq. bareta
    assert p.quincke_rate == pytest.approx(0.787, abs=5e-4)  # eq. non_omega_QR, Ē = 1.5


def test_frozen():
    p = Params(E=1.5, mu=635, alpha=0.3)
    with pytest.raises(AttributeError):
        p.E = 2.0  # type: ignore[misc]


def test_toml(tmp_path):
    f = tmp_path / "run.toml"
    f.write_text('[params]\nE = 1.5\nmu = 635\nalpha = 0.3\n[numerics]\nn = 101\ndt = 2.5e-3\n')
    p, nm = load_toml(f, t_end=50.0)
    assert (p.E, p.mu, p.alpha, nm.n, nm.dt, nm.t_end) == (1.5, 635, 0.3, 101, 2.5e-3, 50.0)
    f.write_text("[params]\nE = 1.5\nmu = 635\nalpha = 0.3\nalhpa = 2\n")
    with pytest.raises(ParameterError, match="unknown key.*alhpa"):
        load_toml(f)
    f.write_text("[param]\nE = 1.5\n")
    with pytest.raises(ParameterError, match="unknown section.*param"):
        load_toml(f)
    f.write_text("[params]\nE = 1.5\n")
    with pytest.raises(ParameterError, match=r"missing required parameter\(s\) mu, alpha"):
        load_toml(f)
    f.write_text("")  # an empty file names every missing parameter, not Params.__init__'s arguments
    with pytest.raises(ParameterError, match=r"missing required parameter\(s\) E, mu, alpha") as err:
        load_toml(f)
    assert "__init__" not in str(err.value)
    f.write_text("[params\nE = ")
    with pytest.raises(ParameterError, match="not valid TOML"):
        load_toml(f)


@given(
    alpha=st.floats(allow_nan=True, allow_infinity=True, width=64),
    mu=st.floats(allow_nan=True, allow_infinity=True, width=64),
)
def test_any_float_is_accepted_or_rejected_cleanly(alpha, mu):
    # Property: every float either builds a valid object or raises ParameterError — never anything else.
    try:
        p = Params(E=1.5, mu=mu, alpha=alpha)
    except ParameterError:
        return
    assert p.alpha > 0 and p.mu > 0 and math.isfinite(p.eta)
