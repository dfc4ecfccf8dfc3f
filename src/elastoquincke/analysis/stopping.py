"""Stop a run when decided: the stopping rule *is* the classifier (paper §3; issue "stop when decided").

:class:`StopWhenDecided` collects the saved samples (t, Ω) of a running simulation and, every so
often, calls :func:`~.regimes.classify` — the very function :func:`~.summary.summarize` uses, with
the same arguments (Ω_QR and κ from the run's attributes, :meth:`StopWhenDecided.from_attrs`) — on
the samples so far. The run is *decided* as soon as that classification is not ``"undecided"``:

* stationary — Ω below the zero tolerance over the last window, or decaying at a well-fitted
  negative growth rate (rules 2 and 6 of :mod:`.regimes`);
* spinning — Ω constant over the last window (rules 3 and 5);
* oscillating — the last ``n_periods`` [5] periods repeat within ``period_rtol`` (rule 4).

There is no second set of thresholds: the keyword options are those of :func:`~.regimes.classify`
and go to it unchanged. A run stopped here and summarised afterwards gets the same regime, because
:func:`~.summary.summarize` classifies the same samples with the same function.

Cost. :func:`~.regimes.classify` is linear in the number n of samples so far. It is evaluated only
when at least ``every_samples`` [50] samples *and* at least ``every_frac`` [5 %] of the elapsed
simulated time have passed since the last evaluation. The second condition makes the evaluation
points grow geometrically (n_k ≥ 1.05 n_{k-1} for equally spaced samples), so the total work up to
n samples is at most Σ n_k ≤ n / (1 - 1/1.05) = 21 n sample-operations — a bounded, constant cost
per saved sample (measured on 2 loaded cores: one evaluation 6 ms at 3000 samples, 17 ms at 40000;
in all 20–70 µs per saved sample, against ~1 ms of stepping per sample for the N = 201 model at
Δt = 5e-3 and the default save interval); the first condition caps the number of evaluations at n/50.
The price is latency: the run stops at most ``every_frac`` of its elapsed time (or 50 samples) after
the moment it could first have been classified.

Three dimensions (``Params(motion="3d")``). :class:`StopWhenDecided3D` keeps (t, Ω, e_p) and calls
:func:`~.three_d.classify_3d`, the classifier of :func:`~.three_d.summarize_3d`; it decides on the
regimes of :data:`DECIDABLE_3D` (not on ``quasi-periodic`` or ``irregular``, which say that nothing
has settled yet). :func:`rule_for` picks the rule of a run from its ``model`` attribute. One
evaluation classifies |Ω| and each component of Ω (four calls of :func:`~.regimes.classify`) and
measures ``out_of_plane`` on two windows, so it costs about five planar evaluations, against a 3D step
2.1–2.5× the planar one.

Stop when the growth rate is known (``Numerics(stop="growth")``). A run that is used only for the
growth rate σ_r of its linear phase (Figs. 13–14; :func:`~elastoquincke.thresholds.critical_mu1_from_growth`
places it by the sign of σ_r) needs only that phase. Near μ̄_cri1 (|σ_r| ~ 1e-3) such a run is neither
decayed to a tolerance nor periodic within ``t_end``, so the classifier alone never stops it.
:class:`StopWhenGrowthKnown` evaluates on the same schedule: first the classifier (a decided run stops
as with ``"decided"``); otherwise :func:`~.signals.fit_growth_rate` — the very fit, with the same
arguments, that :func:`~.summary.summarize` reports as ``growth_rate`` — on the samples so far, and
the run stops once :func:`growth_known` accepts that fit:

* it is a fit of peaks (``method="peaks"``) over at least ``min_peaks`` [:data:`GROWTH_MIN_PEAKS`] peaks;
* two disjoint halves of the fitted peaks (first and second half, each fitted by least squares on
  log|peak| alone) agree with each other: |σ_1 − σ_2| ≤ ``rtol``·|σ_r| + ``atol_frac``·σ_i
  [:data:`GROWTH_RTOL`, :data:`GROWTH_ATOL_FRAC`], and σ_1, σ_2, σ_r have one sign — the rate no longer
  drifts (faster modes have died, no saturation has set in);
* the side is clear: |σ_r| > ``n_stderr`` [:data:`GROWTH_N_STDERR`] standard errors (the placement of
  :func:`~elastoquincke.thresholds.side_growth` asks for 2);
* still linear: the largest fitted peak is at most ``amp_max`` [:data:`GROWTH_AMP_MAX`] × Ω_QR (for a
  Stuart–Landau saturation the rate there is low by (A/A_sat)², negligible while A ≪ A_sat).

The run's summary then fits the same samples with the same function, so it reports the accepted σ_r.
The reason is recorded in the file like a decision (``stopped_when_decided`` =
``"growth rate known: ..."``, ``t_stopped``). What the fit itself demands also holds: a growing run
is fitted only once its peaks have grown by an e-fold (or saturated), so a run just above μ̄_cri1
stops after ≈ 1/σ_r, a decaying one after ``min_peaks`` peaks past the transient. A run growing so
slowly that its peaks cannot grow by that e-fold before ``t_end`` (:func:`growth_unreachable`: every
peak past the transient fitted, halves agreeing, σ·(t_end − t_first) ≤ :data:`GROWTH_EFOLD_FRAC`)
stops too: the full-length run would end unfitted (σ_r NaN, unplaced) just the same; its reason reads
``"growth rate known: growth too slow to be fitted by t_end ..."``. Planar models only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .regimes import Classification, classify
from .signals import WINDOW_FRAC, GrowthFit, _ols, fit_growth_rate

__all__ = ["Decision", "StopWhenDecided", "StopWhenDecided3D", "StopWhenGrowthKnown", "DECIDABLE_3D",
           "rule_for", "growth_known", "EVERY_SAMPLES", "EVERY_FRAC", "GROWTH_MIN_PEAKS", "GROWTH_RTOL",
           "GROWTH_ATOL_FRAC", "GROWTH_N_STDERR", "GROWTH_AMP_MAX", "GROWTH_EFOLD_FRAC",
           "growth_unreachable"]

#: Evaluate the classifier at most every EVERY_SAMPLES saved samples ...
EVERY_SAMPLES = 50
#: ... and at most every EVERY_FRAC × the elapsed simulated time (both must have passed).
EVERY_FRAC = 0.05


@dataclass(frozen=True)
class Decision:
    """The outcome of the last evaluation: ``decided`` (bool), ``regime`` (one of
    :data:`~.regimes.REGIMES`), ``reason`` (the classifier's), the time ``t`` and number of samples
    ``n_samples`` it was made on, and the full :class:`~.regimes.Classification`."""

    decided: bool
    regime: str
    reason: str
    t: float = math.nan
    n_samples: int = 0
    classification: Classification | None = field(default=None, compare=False)
    #: ``"regime"`` (the classifier decided) or ``"growth"`` (:func:`growth_known` accepted the fit).
    by: str = "regime"

    def summary(self) -> str:
        """``"<regime>: <reason>"`` (or ``"growth rate known: <reason>"``) — the text recorded in a
        run's ``stopped_when_decided`` attribute."""
        if self.by == "growth":
            return f"growth rate known: {self.reason}"
        return f"{self.regime}: {self.reason}"


_NOT_YET = Decision(False, "undecided", "not evaluated yet")


class StopWhenDecided:
    """Accumulates (t, Ω) and says when :func:`~.regimes.classify` can classify the run.

    Parameters
    ----------
    quincke_rate, kappa
        Ω_QR (scale of "zero") and κ (transient skipped by the growth fit), as :func:`classify`
        takes them; :meth:`from_attrs` reads them from a run's attributes exactly as
        :func:`~.summary.summarize` does.
    every_samples, every_frac
        Evaluation spacing (module docstring, "Cost"): at least ``every_samples`` new samples and
        ``every_frac`` of the elapsed simulated time since the last evaluation.
    **classify_options
        Passed unchanged to :func:`classify` (``zero_tol``, ``spin_rtol``, ``period_rtol``, …).

    Use: :meth:`add` every saved sample; :meth:`check` (cheap unless an evaluation is due) returns
    the current :class:`Decision`.
    """

    def __init__(self, *, quincke_rate: float | None = None, kappa: float | None = None,
                 every_samples: int = EVERY_SAMPLES, every_frac: float = EVERY_FRAC,
                 **classify_options: Any) -> None:
        if int(every_samples) < 1:
            raise ValueError(f"every_samples must be >= 1, got {every_samples!r}")
        if not (math.isfinite(float(every_frac)) and float(every_frac) >= 0):
            raise ValueError(f"every_frac must be finite and >= 0, got {every_frac!r}")
        self.quincke_rate = quincke_rate
        self.kappa = kappa
        self.every_samples = int(every_samples)
        self.every_frac = float(every_frac)
        self.classify_options = dict(classify_options)
        self._t = np.empty(1024)
        self._x = np.empty(1024)
        self._n = 0
        self._n_eval = 0          # samples at the last evaluation
        self._t_eval = -math.inf  # time of the last evaluation
        self.evaluations = 0
        self.decision = _NOT_YET

    @classmethod
    def from_attrs(cls, attrs: dict, **options: Any) -> StopWhenDecided:
        """The rule for a run with these global attributes (Ω_QR and κ as :func:`summarize` gets them)."""
        from .summary import _kappa, quincke_rate_from_attrs

        return cls(quincke_rate=quincke_rate_from_attrs(attrs), kappa=_kappa(attrs), **options)

    #: The saved series (names of the run's records and file variables) the rule reads.
    SERIES = ("t", "omega")

    @property
    def n_samples(self) -> int:
        return self._n

    def add_state(self, st) -> None:
        """Record one saved sample from the run's state (its ``t`` and ``omega``)."""
        self.add(st.t, st.omega)

    def extend_series(self, series: dict, checked=None) -> None:
        """:meth:`extend` with the run's saved series by name (a resumed run's history)."""
        self.extend(series["t"], series["omega"], checked)

    def add(self, t: float, omega: float) -> None:
        """Record one saved sample."""
        if self._n == self._t.size:
            self._t = np.concatenate([self._t, np.empty_like(self._t)])
            self._x = np.concatenate([self._x, np.empty_like(self._x)])
        self._t[self._n] = t
        self._x[self._n] = omega
        self._n += 1

    def extend(self, t, omega, checked=None) -> None:
        """Record many samples (e.g. the history of a resumed run).

        ``checked`` (boolean mask, optional): the samples at which the run called :meth:`check`. The
        evaluation schedule is replayed on them without evaluating (they were undecided, or the run
        would have stopped there), so a resumed run evaluates — and stops — exactly where the
        uninterrupted run would.
        """
        t = np.asarray(t, float).ravel()
        x = np.asarray(omega, float).ravel()
        mask = np.zeros(t.size, bool) if checked is None else np.asarray(checked, bool).ravel()
        for a, b, c in zip(t, x, mask):
            self.add(float(a), float(b))
            if c and self.due():
                self._n_eval, self._t_eval = self._n, float(a)

    def due(self) -> bool:
        """Whether an evaluation is due (module docstring, "Cost")."""
        if self._n - self._n_eval < self.every_samples:
            return False
        t_now, t_first = self._t[self._n - 1], self._t[0]
        return t_now - self._t_eval >= self.every_frac * (t_now - t_first)

    def evaluate(self) -> Decision:
        """Classify the samples so far now (whether due or not)."""
        n = self._n
        t, x = self._t[:n], self._x[:n]
        c = classify(t, x, quincke_rate=self.quincke_rate, kappa=self.kappa, **self.classify_options)
        self._n_eval, self._t_eval = n, (float(t[-1]) if n else -math.inf)
        self.evaluations += 1
        self.decision = Decision(c.regime != "undecided", c.regime, c.reason,
                                 float(t[-1]) if n else math.nan, n, c)
        return self.decision

    def check(self) -> Decision:
        """The current decision, re-evaluated when due (once decided, it stays decided)."""
        if not self.decision.decided and self.due():
            return self.evaluate()
        return self.decision


#: Regimes of :func:`~.three_d.classify_3d` on which a 3D run stops. ``quasi-periodic`` and ``irregular``
#: are not among them: they say that |Ω| has *not* settled over the run so far (bounded, not
#: repeating), which a longer run can overturn (a slow transient such as the planar beating leaving its
#: plane looks like that), so a 3D run that is neither runs to ``t_end``.
DECIDABLE_3D = ("stationary", "axial-spinning", "spinning", "whirling", "oscillating", "oscillating-3d")


class StopWhenDecided3D(StopWhenDecided):
    """The rule for the 3D model (``Params(motion="3d")``): :func:`~.three_d.classify_3d` — the function
    :func:`~.three_d.summarize_3d` classifies a finished 3D run with — on the samples so far of Ω and
    e_p (3-vectors), decided once its regime is one of :data:`DECIDABLE_3D`.

    The classifier's own conditions make the decision conservative (``docs/three_d.md``, "Analysis"):
    stationary when every component of Ω (or |Ω|) has decayed; axial spinning when |Ω| has converged
    within ``spin_rtol`` with Ω ∥ e_p; a periodic state when |Ω| repeats over ``n_periods`` periods
    *and* its distance from a plane (``out_of_plane``) is the same over the last two such windows, so
    that the planar beating that is still leaving its plane is not decided. Same evaluation schedule
    and options as :class:`StopWhenDecided`; the same :class:`Decision` (its ``classification`` is the
    dict of :func:`~.three_d.classify_3d`).
    """

    SERIES = ("t", "omega", "omega_y", "omega_z", "e_p_x", "e_p_y", "e_p_z")

    def __init__(self, **kw: Any) -> None:
        super().__init__(**kw)
        self._x = np.empty((1024, 6))

    @classmethod
    def from_attrs(cls, attrs: dict, **options: Any) -> StopWhenDecided3D:
        """The rule for a 3D run with these attributes (Ω_QR and κ as :func:`summarize_3d` gets them)."""
        from .three_d import _attr, _quincke_rate

        return cls(quincke_rate=_quincke_rate(attrs), kappa=_attr(attrs, "kappa"), **options)

    def add(self, t: float, omega, e_p=None) -> None:  # type: ignore[override]
        """Record one saved sample: t, Ω (3-vector) and e_p (3-vector)."""
        if e_p is None:
            raise ValueError("the 3D rule needs e_p with each sample of Omega")
        if self._n == self._t.size:
            self._t = np.concatenate([self._t, np.empty_like(self._t)])
            self._x = np.concatenate([self._x, np.empty_like(self._x)])
        self._t[self._n] = t
        self._x[self._n, :3] = omega
        self._x[self._n, 3:] = e_p
        self._n += 1

    def add_state(self, st) -> None:
        """Record one saved sample from a 3D state (``t``, ``omega``, ``e_p``: the values of its record)."""
        self.add(st.t, st.omega, st.e_p)

    def extend(self, t, omega, checked=None, *, e_p=None) -> None:  # type: ignore[override]
        """Record many samples: t (n,), Ω and e_p (n, 3); ``checked`` as :meth:`StopWhenDecided.extend`."""
        t = np.asarray(t, float).ravel()
        om = np.asarray(omega, float).reshape(-1, 3)
        ep = np.asarray(e_p, float).reshape(-1, 3)
        mask = np.zeros(t.size, bool) if checked is None else np.asarray(checked, bool).ravel()
        for a, w, e, c in zip(t, om, ep, mask):
            self.add(float(a), w, e)
            if c and self.due():
                self._n_eval, self._t_eval = self._n, float(a)

    def extend_series(self, series: dict, checked=None) -> None:
        self.extend(series["t"], np.stack([series[k] for k in ("omega", "omega_y", "omega_z")], axis=1),
                    checked, e_p=np.stack([series[k] for k in ("e_p_x", "e_p_y", "e_p_z")], axis=1))

    def evaluate(self) -> Decision:
        from .three_d import classify_3d

        n = self._n
        t, x = self._t[:n], self._x[:n]
        c = classify_3d(t, x[:, :3], x[:, 3:], quincke_rate=self.quincke_rate, kappa=self.kappa,
                        **self.classify_options)
        self._n_eval, self._t_eval = n, (float(t[-1]) if n else -math.inf)
        self.evaluations += 1
        regime = c["regime"]
        self.decision = Decision(regime in DECIDABLE_3D, regime, c["reason"],
                                 float(t[-1]) if n else math.nan, n, c)
        return self.decision


#: Growth rule (module docstring): at least this many fitted peaks (4 periods of the alternating peaks).
GROWTH_MIN_PEAKS = 8
#: ... the two halves' rates agree within GROWTH_RTOL·|σ_r| + GROWTH_ATOL_FRAC·σ_i ...
GROWTH_RTOL = 0.05
GROWTH_ATOL_FRAC = 1e-4
#: ... |σ_r| exceeds this many standard errors ...
GROWTH_N_STDERR = 4.0
#: ... and the largest fitted peak is at most this fraction of Ω_QR (still linear).
GROWTH_AMP_MAX = 0.01
#: A growing run whose peaks grow by at most this fraction of an e-fold by t_end cannot be fitted.
GROWTH_EFOLD_FRAC = 0.8


def _halves(gf: GrowthFit, rtol: float, atol_frac: float) -> tuple[bool, float, float, float]:
    """Least-squares rates of the first and second half of the fitted peaks, and whether they agree
    with each other within rtol·|σ_r| + atol_frac·σ_i and share the sign of σ_r."""
    la = np.log(np.abs(gf.peak_value))
    h = gf.peak_t.size // 2
    r1 = _ols(gf.peak_t[:h], la[:h])[0]
    r2 = _ols(gf.peak_t[h:], la[h:])[0]
    freq = gf.frequency if math.isfinite(gf.frequency) else 0.0
    tol = rtol * abs(gf.rate) + atol_frac * freq
    return bool(abs(r1 - r2) <= tol and np.sign(r1) == np.sign(r2) == np.sign(gf.rate)), r1, r2, tol


def growth_unreachable(t, x, *, t_end: float, kappa: float | None = None, min_peaks: int = GROWTH_MIN_PEAKS,
                       rtol: float = GROWTH_RTOL, atol_frac: float = GROWTH_ATOL_FRAC,
                       efold_frac: float = GROWTH_EFOLD_FRAC) -> tuple[bool, str]:
    """Will :func:`~.signals.fit_growth_rate` still find no growth rate at ``t_end``? ``(sure, reason)``.

    That fit places a *growing* run only once its peaks have grown by an e-fold (or saturated). Here
    every peak of |x| after the fit's transient skip (t_0 + 10/κ) is fitted by least squares
    (:func:`~.signals.fit_growth_rate_between`); when there are at least ``min_peaks``, the two halves
    agree (as in :func:`growth_known`), the rate σ is positive, and even at that rate the peaks grow by
    at most ``efold_frac`` [:data:`GROWTH_EFOLD_FRAC`] of an e-fold by ``t_end``
    (σ·(t_end − t_first peak) ≤ efold_frac), the full-length run would end unfitted as well: a run
    that close to μ̄_cri1 is placed by no growth fit within ``t_end``.
    """
    from .signals import N_RELAX, fit_growth_rate_between

    t = np.asarray(t, float)
    if t.size < 5:
        return False, "too few samples"
    t_skip = t[0] + (N_RELAX / kappa if kappa and kappa > 0 else 0.0)
    gf = fit_growth_rate_between(t, x, t_skip, kind="abs", min_peaks=max(int(min_peaks), 4))
    if not (math.isfinite(gf.rate) and gf.rate > 0):
        return False, f"no slow growth ({gf.reason or f'rate {gf.rate:.3g}'})"
    ok, r1, r2, tol = _halves(gf, rtol, atol_frac)
    if not ok:
        return False, f"halves disagree ({r1:.4g} vs {r2:.4g}, tolerance {tol:.2g})"
    reach = gf.rate * (float(t_end) - gf.t_start)
    if not reach <= efold_frac:
        return False, f"may reach {reach:.3g} e-folds by t_end"
    return True, (f"growth too slow to be fitted by t_end = {float(t_end):g}: sigma_r ~ {gf.rate:.4g} over "
                  f"{gf.n_points} peaks (halves {r1:.4g} / {r2:.4g}) gives {reach:.3g} < {efold_frac:g} "
                  "of the e-fold the fit needs")


def growth_known(gf: GrowthFit, *, quincke_rate: float | None = None, min_peaks: int = GROWTH_MIN_PEAKS,
                 rtol: float = GROWTH_RTOL, atol_frac: float = GROWTH_ATOL_FRAC,
                 n_stderr: float = GROWTH_N_STDERR, amp_max: float = GROWTH_AMP_MAX) -> tuple[bool, str]:
    """Is the growth rate of this fit (:func:`~.signals.fit_growth_rate`) known with confidence?
    ``(known, reason)``; the conditions are those of the module docstring ("Stop when the growth rate
    is known"); ``quincke_rate`` Ω_QR is the amplitude scale (1 when not given)."""
    if gf.method != "peaks" or not math.isfinite(gf.rate):
        return False, f"no fit of peaks ({gf.reason or gf.method})"
    n = int(gf.peak_t.size)
    if n < max(int(min_peaks), 4):
        return False, f"{n} fitted peaks (need {min_peaks})"
    ok, r1, r2, tol = _halves(gf, rtol, atol_frac)
    if not ok:
        return False, f"halves disagree ({r1:.4g} vs {r2:.4g}, tolerance {tol:.2g})"
    if math.isfinite(gf.stderr) and not abs(gf.rate) > n_stderr * gf.stderr:
        return False, f"rate {gf.rate:.4g} within {n_stderr:g} standard errors ({gf.stderr:.2g}) of 0"
    scale = quincke_rate if (quincke_rate is not None and quincke_rate > 0) else 1.0
    a_max = float(np.max(np.abs(gf.peak_value)))
    if not a_max <= amp_max * scale:
        return False, f"largest fitted peak {a_max:.3g} > {amp_max:g} x {scale:.4g} (not linear)"
    return True, (f"sigma_r = {gf.rate:.6g} +- {gf.stderr:.2g} over {n} peaks, t = {gf.t_start:.4g} ... "
                  f"{gf.t_end:.4g}; halves {r1:.6g} / {r2:.6g} (tolerance {tol:.2g}); largest peak "
                  f"{a_max:.3g}")


class StopWhenGrowthKnown(StopWhenDecided):
    """The rule of ``Numerics(stop="growth")``: the classifier first (as :class:`StopWhenDecided`), else
    :func:`~.signals.fit_growth_rate` on the samples so far — the fit of :func:`~.summary.summarize`
    (κ from the attributes, the same ``window_frac``) — accepted by :func:`growth_known`.

    ``growth_options`` (a dict, optional) go to :func:`growth_known` (``min_peaks``, ``rtol``,
    ``atol_frac``, ``n_stderr``, ``amp_max``); the rest as :class:`StopWhenDecided`. ``growth_fit``
    holds the last fit evaluated.
    """

    def __init__(self, *, growth_options: dict | None = None, t_end: float | None = None, **kw: Any) -> None:
        super().__init__(**kw)
        self.growth_options = dict(growth_options or {})
        self.t_end = None if t_end is None else float(t_end)
        self.growth_fit: GrowthFit | None = None

    @classmethod
    def from_attrs(cls, attrs: dict, **options: Any) -> StopWhenGrowthKnown:
        """As :meth:`StopWhenDecided.from_attrs`, with the run's ``t_end`` (:func:`growth_unreachable`)."""
        if "t_end" in attrs and "t_end" not in options:
            options["t_end"] = float(attrs["t_end"])
        return super().from_attrs(attrs, **options)

    def evaluate(self) -> Decision:
        d = super().evaluate()
        if d.decided:
            return d
        n = self._n
        t, x = self._t[:n], self._x[:n]
        if n < 5:
            return d
        wf = self.classify_options.get("window_frac", WINDOW_FRAC)
        gf = fit_growth_rate(t, x, kappa=self.kappa, window_frac=wf)
        self.growth_fit = gf
        known, why = growth_known(gf, quincke_rate=self.quincke_rate, **self.growth_options)
        if not known and not math.isfinite(gf.rate) and self.t_end is not None:
            opts = {k: v for k, v in self.growth_options.items() if k in ("min_peaks", "rtol", "atol_frac")}
            known, why = growth_unreachable(t, x, t_end=self.t_end, kappa=self.kappa, **opts)
        if known:
            self.decision = Decision(True, d.regime, why, d.t, d.n_samples, d.classification, by="growth")
        return self.decision


def rule_for(attrs: dict, rule: str = "decided", **options: Any) -> StopWhenDecided:
    """The stopping rule ``rule`` (``Numerics.stop``: ``"decided"`` or ``"growth"``) of a run with these
    attributes. ``"decided"``: :class:`StopWhenDecided3D` for the models that
    :func:`~.three_d.summarize_3d` summarises (``"full3d"``, ``"particle3d"``), else
    :class:`StopWhenDecided` — the rule is always the classifier of the run's own summary.
    ``"growth"``: :class:`StopWhenGrowthKnown` (planar models only: a 3D run raises ``ValueError``)."""
    from .summary import SUMMARISERS
    from .three_d import summarize_3d

    model = attrs.get("model", "")
    model = model.decode() if isinstance(model, bytes) else str(model)
    three_d = SUMMARISERS.get(model) is summarize_3d
    if rule == "growth":
        if three_d:
            raise ValueError(f"stop='growth' is for the planar models, not {model!r} (use 'decided')")
        return StopWhenGrowthKnown.from_attrs(attrs, **options)
    if rule != "decided":
        raise ValueError(f"rule must be 'decided' or 'growth', got {rule!r}")
    cls = StopWhenDecided3D if three_d else StopWhenDecided
    return cls.from_attrs(attrs, **options)
