"""The scheme registry (numerics/registry.py): one table of schemes that params, make_stepper and the
blow-up message all read, light to import, and an acyclic numerics package (issue 10, Structure)."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

import elastoquincke.numerics as numerics_pkg
from elastoquincke import Numerics, Params
from elastoquincke.numerics import registry
from elastoquincke.numerics.registry import SCHEME_TABLE, make_stepper, model_of, scheme_info, scheme_names
from elastoquincke.params import SCHEMES, ParameterError

P = Params(E=1.5, mu=635, alpha=0.3)


def test_params_takes_the_scheme_names_from_the_registry():
    assert SCHEMES == scheme_names() == ("bdf2", "paper", "bdf2-adaptive")
    with pytest.raises(ParameterError, match="scheme must be one of bdf2, paper, bdf2-adaptive, got 'euler'"):
        Numerics(scheme="euler")
    with pytest.raises(ValueError, match="unknown scheme 'euler'"):
        scheme_info("euler")


def test_every_entry_builds_a_stepper_for_every_model_it_declares():
    for info in SCHEME_TABLE:
        assert info.order in (1, 2) and info.description
        for model in info.builders:
            params = {"full": P, "particle": P.replace(filament=False), "full3d": P.replace(motion="3d"),
                      "particle3d": P.replace(filament=False, motion="3d"),
                      "full-rpy": P.replace(hydrodynamics="rpy"),
                      "full3d-rpy": P.replace(motion="3d", hydrodynamics="rpy"),
                      "multi3d": P.replace(motion="3d", clamps=((0.0, 0.0), (1.5708, 1.5708)))}[model]
            assert model_of(params) == model
            nm = Numerics(n=21, dt=5e-3, t_end=1.0, scheme=info.name)
            s = make_stepper(params, nm)
            # the output layout: "full-rpy" runs are written as "full" (hydrodynamics is in the params)
            assert s.model == model.removesuffix("-rpy") and s.dt == 5e-3
            st = s.step(s.initial_state())
            # an adaptive scheme's step goes to the next saved sample (docs/architecture.md)
            k = nm.save_stride if info.adaptive else 1
            assert st.step == k and st.t == pytest.approx(k * 5e-3)
            assert {"torque_elastic", "torque_electric", "torque_hydro"} <= set(s.diagnostics(st))
            if model in ("full", "full3d"):
                assert s.grid.n == 21 and st.r.shape == (21, 2 if model == "full" else 3)


def test_unknown_backend_and_model():
    with pytest.raises(ValueError, match="backend must be one of numba, numpy"):
        make_stepper(P, Numerics(n=21), backend="fortran")
    info = registry.SchemeInfo(name="x", order=1, description="d", builders={"full": "a:b"})
    with pytest.raises(ValueError, match="no stepper for the model 'particle'"):
        info.builder("particle")


def test_stability_hints():
    # Appendix A's lagged penalty: stable only for beta_p*dt <~ 0.5 (the paper's scheme, with filament)
    hint = scheme_info("paper").stability_hint(P, 1e-2)
    assert hint == ("The paper's lagged-tension scheme is stable only for beta_p*dt <~ 0.5 (here "
                    "beta_p*dt = 1): reduce dt to <= 0.005.")
    assert scheme_info("paper").stability_hint(P, 5e-3) is None
    assert scheme_info("paper").stability_hint(P.replace(filament=False), 1e-2) is None
    assert scheme_info("bdf2").stability_hint(P, 1.0) is None


def test_blow_up_message_uses_the_hint():
    from elastoquincke.simulation import _blow_up_message

    msg = _blow_up_message(P, Numerics(dt=1e-2, scheme="paper"), 12.5, "boom")
    assert msg == ("numerical blow-up at t = 12.5: boom. The paper's lagged-tension scheme is stable only "
                   "for beta_p*dt <~ 0.5 (here beta_p*dt = 1): reduce dt to <= 0.005.")
    msg = _blow_up_message(P, Numerics(dt=1e-2, scheme="bdf2"), 12.5, "boom")
    assert msg.endswith("Reduce dt (e.g. halve it) or increase n; the data up to the last good sample "
                        "are kept.")


def test_registry_and_params_import_no_kernels():
    code = ("import sys; import elastoquincke.params, elastoquincke.numerics.registry; "
            "print(sorted(m for m in sys.modules if m.startswith('numba') "
            "or m.startswith('elastoquincke.numerics.') and m != 'elastoquincke.numerics.registry'))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    loaded = ast.literal_eval(out)
    assert not [m for m in loaded if m.startswith("numba") or m.split(".")[-1] in
                ("fast", "bdf2", "_jit", "_paper_kernels", "_bdf2_kernels", "banded")]


def _numerics_imports() -> dict[str, set[str]]:
    """Sibling modules each numerics module imports (at any depth of its body)."""
    root = Path(numerics_pkg.__file__).parent
    names = {p.stem for p in root.glob("*.py")}
    graph = {}
    for p in root.glob("*.py"):
        deps = set()
        for node in ast.walk(ast.parse(p.read_text())):
            if isinstance(node, ast.ImportFrom) and node.level == 1:
                if node.module:
                    deps.add(node.module.split(".")[0])
                else:
                    deps.update(a.name for a in node.names)
            elif isinstance(node, ast.ImportFrom) and node.module and node.module.startswith(
                    "elastoquincke.numerics."):
                deps.add(node.module.split(".")[2])
        graph[p.stem] = deps & names
    return graph


#: the modules of the schemes and of the planar models (the whole src/ graph is walked by
#: tests/test_structure.py); every module they reach is checked too
SCHEME_MODULES = ("registry", "state", "stepper", "paper_numpy", "fast", "bdf2", "particle", "prescribed")


def test_numerics_has_no_import_cycle_and_nothing_imports_the_compatibility_module():
    graph = _numerics_imports()
    assert not [m for m, deps in graph.items() if "stepper" in deps]
    done, active = set(), []

    def visit(m):
        assert m not in active, f"import cycle: {' -> '.join(active + [m])}"
        if m in done:
            return
        active.append(m)
        for d in graph[m]:
            visit(d)
        active.pop()
        done.add(m)

    for m in SCHEME_MODULES:
        visit(m)
    assert graph["registry"] == set() and graph["state"] == set()  # the two leaves
