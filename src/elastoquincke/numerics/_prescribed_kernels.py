"""Compiled multi-step loop of the prescribed-oscillation mode (§4.2, Table 1), for
:meth:`.prescribed.FastPrescribedStepper.advance`.

:func:`prescribed_advance` takes many steps of :func:`._paper_kernels.prescribed_step` in one call:
per step it evaluates the prescribed motion θ'(t) = Θ̃ sin(σ_i t) at the new time level t^{k+1}
(base position V + δ e_r(θ'), tangent e_r(θ'), velocity δ θ'_t e_θ, with the pivot V at the origin),
the effective base velocity of the tension condition and the nine base right-hand sides — the
arithmetic of :meth:`.prescribed.FastPrescribedStepper.step`, term by term — so that no Python object
is built per step.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import njit
from ._paper_kernels import _finite_step, prescribed_step

__all__ = ["prescribed_advance"]


@njit
def prescribed_advance(r, step0, n_steps, dt, delta, amplitude, sigma_i, c1, w1, prm, SS, SW, bw, ext0,
                       lastrow, kl, M, ext, work):  # pragma: no cover - compiled
    """``n_steps`` (>= 1) prescribed steps from r^k at step index ``step0``, stopping after the first
    step whose r is not finite.

    ``c1``, ``w1``: nodes and weights of the one-sided D1 stencil at s = 0 (r_s^k(0) for the base
    flux of eq. fila_T, as :meth:`.prescribed.PrescribedBaseStepper.solve_tension`). Returns
    ``(out, n_done)``: the array of the last step taken, as :func:`prescribed_step` returns it, and
    the number of steps taken.
    """
    n = r.shape[0]
    nu = 2 * n + 5
    h = prm[0]
    u_eff = np.empty(2)
    b = np.empty(9)
    out = np.empty(0)
    done = 0
    while done < n_steps:
        t1 = (step0 + done + 1) * dt
        a = amplitude * math.sin(sigma_i * t1)
        rate = amplitude * sigma_i * math.cos(sigma_i * t1)
        ca, sa = math.cos(a), math.sin(a)
        jy, jz = 0.0 + delta * ca, 0.0 + delta * sa
        vr = delta * rate
        uy, uz = vr * -sa, vr * ca
        # r_s^k(0), and r_s·r_t|_0 = e_r·U (zero up to round-off) put along it
        sy, sz = 0.0, 0.0
        for j in range(c1.shape[0]):
            sy += w1[j] * r[c1[j], 0]
            sz += w1[j] * r[c1[j], 1]
        flux = ca * uy + sa * uz
        nrm = sy * sy + sz * sz
        u_eff[0] = flux * sy / nrm
        u_eff[1] = flux * sz / nrm
        b[0], b[1], b[2], b[3], b[4] = uy, uz, rate, 0.0, 0.0
        b[5], b[6], b[7], b[8] = jy, jz, ca * h, sa * h
        out = prescribed_step(r, u_eff, b, prm, SS, SW, bw, ext0, lastrow, kl, M, ext, work)
        done += 1
        if not _finite_step(out, n):
            break
        r = out[5:nu].reshape(n, 2)
    return out, done
