"""The body mode and the wheel hop of a run, from the free decay after the bump.

:func:`free_decay_modes` fits damped sinusoids (:func:`~validate.modes.identify.identify_modes`)
to the measured and to the simulated window over the same interval, names the modes, decides
for each quantity whether the data determine it, and gives the simulation's errors against the
measurement beside the model's eigenvalues. A quantity the data do not determine is None with
a note that says why, never a guess.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from validate.errors import ProcessingError
from validate.modes.identify import ModalFit, Mode, identify_modes

__all__ = [
    "BODY_HOP_SPLIT_HZ",
    "MAX_RESIDUAL",
    "MIN_PERIODS",
    "MIN_SIGNIFICANCE",
    "FreeDecayModes",
    "ModeEstimate",
    "ModePair",
    "free_decay_modes",
]

BODY_HOP_SPLIT_HZ = 4.0
"""Body modes below, wheel hop above (Hz), when the model gives no two modes to split
between (cars: body 0.8-2 Hz, wheel hop 8-15 Hz)."""
MIN_PERIODS = 1.0
"""A mode is resolved when the fitted window holds at least this many of its damped periods."""
MIN_SIGNIFICANCE = 3.0
"""A frequency or damping ratio is determined when it is at least this many times its
standard uncertainty."""
MAX_RESIDUAL = 0.25
"""Largest ``rms(residual)/rms(window)`` of a fit whose damping ratios are kept (at least
15/16 of the window's energy explained): above it the window is still excited (a rough road
after the bump) or holds modes the fit lacks, and the decay it reads is biased low (the
frequencies, at the resonances, hardly)."""
FMIN_HZ, FMAX_HZ = 0.3, 30.0
"""Band of natural frequencies searched (Hz); the top is at most 0.4 fs."""


@dataclass(frozen=True, kw_only=True)
class ModeEstimate:
    """A named mode on one side of the pair.

    Attributes
    ----------
    mode : Mode or None
        The fitted mode with its standard uncertainties; None when the fit was not made or
        found no mode in this mode's band.
    frequency_hz, damping_ratio : float or None
        Natural frequency (Hz) and damping ratio where the data determine them
        (:func:`free_decay_modes`, Notes), else None.
    note : str
        Why a value is None ("" when both are given).
    """

    mode: Mode | None = None
    frequency_hz: float | None = None
    damping_ratio: float | None = None
    note: str = ""

    @property
    def frequency_u_hz(self) -> float | None:
        """u(f_n), Hz, where ``frequency_hz`` is given."""
        return None if self.frequency_hz is None or self.mode is None else self.mode.frequency_u_hz

    @property
    def damping_u(self) -> float | None:
        """u(ζ) where ``damping_ratio`` is given."""
        return None if self.damping_ratio is None or self.mode is None else self.mode.damping_u


def _relative(
    sim: float | None, u_sim: float | None, meas: float | None, u_meas: float | None
) -> tuple[float | None, float | None]:
    """``(s - m)/m`` and its standard uncertainty ``sqrt((u_s/m)² + (s u_m/m²)²)``."""
    if sim is None or meas is None or meas == 0:
        return None, None
    error = (sim - meas) / meas
    if u_sim is None or u_meas is None:
        return error, None
    return error, math.hypot(u_sim / meas, sim * u_meas / meas**2)


@dataclass(frozen=True, kw_only=True)
class ModePair:
    """One named mode (the body mode or the wheel hop) on both sides and in the model.

    Attributes
    ----------
    name : str
        ``"body mode"`` or ``"wheel hop"``.
    measured, simulated : ModeEstimate
        The mode identified in each window, by the same fit over the same interval.
    model : Mode or None
        The model's eigenvalue (:func:`~validate.modes.identify.model_modes`) of this mode;
        None when the model gives none in its band.
    """

    name: str
    measured: ModeEstimate
    simulated: ModeEstimate
    model: Mode | None = None

    @property
    def frequency_error(self) -> float | None:
        """``(f_S - f_M)/f_M`` of the identified natural frequencies; None unless both sides
        determine it."""
        return self._frequency()[0]

    @property
    def frequency_error_u(self) -> float | None:
        """Standard uncertainty of :attr:`frequency_error` (both fits' uncertainties)."""
        return self._frequency()[1]

    @property
    def damping_error(self) -> float | None:
        """``(ζ_S - ζ_M)/ζ_M`` of the identified damping ratios; None unless both sides
        determine it."""
        return self._damping()[0]

    @property
    def damping_error_u(self) -> float | None:
        """Standard uncertainty of :attr:`damping_error`."""
        return self._damping()[1]

    @property
    def note(self) -> str:
        """Why an error is None: each side's note, named (once when both sides share it)."""
        if self.measured.note == self.simulated.note:
            return self.measured.note
        return "; ".join(
            f"{side}: {est.note}"
            for side, est in (("measured", self.measured), ("simulated", self.simulated))
            if est.note
        )

    def _frequency(self) -> tuple[float | None, float | None]:
        s, m = self.simulated, self.measured
        return _relative(s.frequency_hz, s.frequency_u_hz, m.frequency_hz, m.frequency_u_hz)

    def _damping(self) -> tuple[float | None, float | None]:
        s, m = self.simulated, self.measured
        return _relative(s.damping_ratio, s.damping_u, m.damping_ratio, m.damping_u)


@dataclass(frozen=True, kw_only=True, eq=False)
class FreeDecayModes:
    """The modes of both windows of a run: the metric table's ``modes`` family.

    Attributes
    ----------
    body, wheel_hop : ModePair
        The two modes.
    start, end : float or None
        The fitted interval ``[start, end)`` on the pair's time base (s from the bump); None
        when no fit was made.
    split_hz : float
        Frequency between the body mode and the wheel hop (Hz).
    measured_fit, simulated_fit : ModalFit or None
        The fits themselves (None where not made).
    note : str
        Why no fit was made at all ("" otherwise).
    """

    body: ModePair
    wheel_hop: ModePair
    start: float | None
    end: float | None
    split_hz: float
    measured_fit: ModalFit | None = None
    simulated_fit: ModalFit | None = None
    note: str = ""

    @property
    def pairs(self) -> tuple[ModePair, ModePair]:
        """``(body, wheel_hop)``."""
        return self.body, self.wheel_hop

    @property
    def method(self) -> str:
        """How the modes were identified, in words (for the report)."""
        fit = self.measured_fit or self.simulated_fit
        how = fit.method if fit is not None else "no fit"
        return (
            f"{how}; body mode below {self.split_hz:.2g} Hz, wheel hop above; a value is kept "
            f"when the window holds at least {MIN_PERIODS:g} damped period of the mode and the "
            f"value is at least {MIN_SIGNIFICANCE:g} times its standard uncertainty, a damping "
            f"ratio only from a fit that leaves at most {MAX_RESIDUAL:.0%} of the window's "
            "r.m.s. unexplained"
        )


def _split(model: Sequence[Mode]) -> tuple[float, Mode | None, Mode | None]:
    """Split frequency (geometric mean of the model's two lowest modes, else
    :data:`BODY_HOP_SPLIT_HZ`) and the model's body mode and wheel hop."""
    modes = sorted(model, key=lambda m: m.frequency_hz)
    split = (
        math.sqrt(modes[0].frequency_hz * modes[1].frequency_hz)
        if len(modes) >= 2
        else BODY_HOP_SPLIT_HZ
    )
    below = [m for m in modes if m.frequency_hz < split]
    above = [m for m in modes if m.frequency_hz >= split]
    return split, (below[0] if below else None), (above[0] if above else None)


def _fit(
    x: Any, fs: float, t0: float, start: float, guess: Sequence[Mode]
) -> tuple[ModalFit | None, str]:
    """The fit of one window and, when it cannot be used, why."""
    try:
        fit = identify_modes(
            x,
            fs,
            t0=t0,
            start=start,
            n_modes=2,
            n_real=1,
            fmin=FMIN_HZ,
            fmax=min(FMAX_HZ, 0.4 * fs),
            decimated=True,
            guess=guess,
        )
    except ProcessingError as exc:
        return None, str(exc).removeprefix("identify modes: ")
    return fit, ""


def _estimate(fit: ModalFit | None, why: str, body: bool, split: float) -> ModeEstimate:
    """The body mode (or the wheel hop) of a fit: its largest mode on that side of the split,
    with each quantity kept only where the data determine it."""
    if fit is None:
        return ModeEstimate(note=why)
    found = [m for m in fit.modes if (m.frequency_hz < split) == body]
    if not found:
        side = "below" if body else "above"
        return ModeEstimate(note=f"no mode found {side} {split:.2g} Hz")
    mode = max(found, key=lambda m: m.amplitude or 0.0)
    length = fit.end - fit.start
    periods = mode.damped_frequency_hz * length
    if periods < MIN_PERIODS:
        return ModeEstimate(
            mode=mode,
            note=(
                f"not resolved: the {length:.2f} s window holds {periods:.2f} period(s) of "
                f"{mode.frequency_hz:.2g} Hz (at least {MIN_PERIODS:g})"
            ),
        )
    notes = []
    freq: float | None = mode.frequency_hz
    zeta: float | None = mode.damping_ratio
    if not _significant(mode.frequency_hz, mode.frequency_u_hz):
        notes.append(
            f"frequency not determined ({_shown(mode.frequency_hz, mode.frequency_u_hz)} Hz)"
        )
        freq = None
    if fit.residual_rms > MAX_RESIDUAL:
        notes.append(
            f"damping not determined: the fit leaves {fit.residual_rms:.0%} of the window's "
            f"r.m.s. unexplained (at most {MAX_RESIDUAL:.0%}); a window still excited (road "
            "input after the bump, more modes) reads as too little decay"
        )
        zeta = None
    elif not _significant(mode.damping_ratio, mode.damping_u):
        notes.append(
            f"too little decay for the damping: ζ = {_shown(mode.damping_ratio, mode.damping_u)}"
            f" (at least {MIN_SIGNIFICANCE:g} u)"
        )
        zeta = None
    return ModeEstimate(mode=mode, frequency_hz=freq, damping_ratio=zeta, note="; ".join(notes))


def _significant(value: float, u: float | None) -> bool:
    return u is not None and math.isfinite(u) and value >= MIN_SIGNIFICANCE * u


def _shown(value: float, u: float | None) -> str:
    return f"{value:.3g} ± {u:.2g}" if u is not None and math.isfinite(u) else f"{value:.3g}"


def free_decay_modes(
    measured: Any,
    simulated: Any,
    fs: float,
    *,
    start: float | None,
    t0: float = 0.0,
    model: Sequence[Mode] = (),
) -> FreeDecayModes:
    """Identify the body mode and the wheel hop in the free decay of both windows.

    Parameters
    ----------
    measured, simulated : array_like
        The aligned windows (equally long, sampled at ``fs``), e.g. in m/s².
    fs : float
        Sampling frequency, Hz.
    start : float or None
        Where the free decay starts on the windows' time base (s): after the last wheel has
        left the bump and the tire is back on the road. None: not known, no fit.
    t0 : float
        Time of the windows' first sample on that base (``-window_pre``).
    model : sequence of Mode
        The model's modes (:func:`~validate.modes.identify.model_modes`): they name the
        modes (split between the two lowest) and start one refinement of each fit.

    Returns
    -------
    FreeDecayModes
        Never raises for data that do not allow an identification: the values are then None
        and the notes say why.

    Notes
    -----
    Both windows are fitted over ``[start, end of window)`` by
    :func:`~validate.modes.identify.identify_modes` with two damped sinusoids and one real
    exponential (the AC coupling's pole, an offset), decimated to about 5 ``fmax``
    (``decimated=True``), from the pencil's best start and from the model's modes. A mode
    below the split frequency ``sqrt(f_1 f_2)`` of the model's two lowest modes is the body
    mode, above it the wheel hop (the largest if several). A quantity is kept when

    - the window holds at least :data:`MIN_PERIODS` damped periods of the mode (resolved);
    - the value is at least :data:`MIN_SIGNIFICANCE` times its standard uncertainty (for
      the damping ratio: enough decay above the residual);
    - for a damping ratio, the fit is a free decay: ``rms(r)/rms(x) <=``
      :data:`MAX_RESIDUAL` (a window still excited by the road reads as too little decay,
      a bias its uncertainty does not hold; the frequency, at the resonance, is kept).

    The errors are ``(S - M)/M`` of the identified values, like for like (the same fit,
    interval and processing on both sides), with ``u = sqrt((u_S/M)² + (S u_M/M²)²)``;
    the eigenvalue beside them shows what the fit recovers from the simulation.
    """
    split, model_body, model_hop = _split(model)
    guess = [m for m in (model_body, model_hop) if m is not None]
    if start is None:
        why = "the start of the free decay is not known"
        return _result(None, "", None, "", model_body, model_hop, split_hz=split, why=why)
    n = min(len(measured), len(simulated))
    if fs > 0 and start >= t0 + n / fs:
        why = (
            f"no free decay in the window: it would start at {start:.3g} s, after the "
            f"window's end at {t0 + n / fs:.3g} s"
        )
        return _result(None, "", None, "", model_body, model_hop, split_hz=split, why=why)
    fit_m, why_m = _fit(measured, fs, t0, start, guess)
    fit_s, why_s = _fit(simulated, fs, t0, start, guess)
    return _result(fit_m, why_m, fit_s, why_s, model_body, model_hop, split_hz=split)


def _result(
    fit_m: ModalFit | None,
    why_m: str,
    fit_s: ModalFit | None,
    why_s: str,
    model_body: Mode | None,
    model_hop: Mode | None,
    *,
    split_hz: float,
    why: str = "",
) -> FreeDecayModes:
    pairs = []
    for name, body, eigen in (("body mode", True, model_body), ("wheel hop", False, model_hop)):
        pairs.append(
            ModePair(
                name=name,
                measured=_estimate(fit_m, why_m or why, body, split_hz),
                simulated=_estimate(fit_s, why_s or why, body, split_hz),
                model=eigen,
            )
        )
    fit = fit_m or fit_s
    return FreeDecayModes(
        body=pairs[0],
        wheel_hop=pairs[1],
        start=None if fit is None else fit.start,
        end=None if fit is None else fit.end,
        split_hz=split_hz,
        measured_fit=fit_m,
        simulated_fit=fit_s,
        note=why,
    )
