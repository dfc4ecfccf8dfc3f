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
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .regimes import Classification, classify

__all__ = ["Decision", "StopWhenDecided", "EVERY_SAMPLES", "EVERY_FRAC"]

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

    def summary(self) -> str:
        """``"<regime>: <reason>"`` — the text recorded in a run's ``stopped_when_decided`` attribute."""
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

    @property
    def n_samples(self) -> int:
        return self._n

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
