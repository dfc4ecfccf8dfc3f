"""Beyond the paper: exact linear stability and continuation of the full discretised model.

* :mod:`.dae` — the semi-discrete model as a DAE ``M q̇ = F(q)`` (lab and co-rotating frames);
* :mod:`.linear` — generalised eigenvalues of its linearisation about the stationary state, the
  exact μ̄_cri1 (model ``"exact"`` of ``elastoquincke critical --model``);
* :mod:`.stepmap` — linearisation of the simulator's own time step (:class:`PaperStepper`);
* :mod:`.interactions` — the same with hydrodynamic interactions (``Params(hydrodynamics="rpy")``):
  the interacting stepper's step map about the stationary state, its μ̄_cri1 (``stability`` and
  ``critical --model exact`` with ``--hydrodynamics rpy``);
* :mod:`.spinning` — steady spinning as a relative equilibrium, its stability and continuation;
* :mod:`.periodic` — self-oscillation as a periodic orbit (shooting), Floquet multipliers;
* :mod:`.three_d` — the 3D model's step map: stationary modes by block (planar / out-of-plane), axial
  spinning, out-of-plane Floquet multipliers of planar orbits, the rotating wave (whirling);
* :mod:`.continuation` — pseudo-arclength continuation;
* :mod:`.minimal` — the same tools for the two-rod minimal model.
"""
