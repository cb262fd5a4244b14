"""ISO 8608 random road profiles of class A–H."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from validate.errors import ModelError
from validate.limits import LENGTH_M, Range, check_samples
from validate.model.road import Road, check_declared, declare

__all__ = ["ISO8608_CLASSES", "SPATIAL_FREQUENCY", "ISO8608Road"]

ISO8608_CLASSES = "ABCDEFGH"

SPATIAL_FREQUENCY = Range(1.0 / LENGTH_M.hi, 1.0 / LENGTH_M.lo, "cycles/m")
"""Band limits ``n_min``, ``n_max``: the wavelengths of :data:`validate.limits.LENGTH_M`."""


@dataclass(frozen=True, eq=False)
class ISO8608Road(Road):
    """A random road of ISO 8608 class A–H, generated reproducibly from a seed.

    Parameters
    ----------
    road_class : str
        ``"A"`` (very good) to ``"H"`` (very poor).
    length : float
        Profile length, m (must cover speed × duration), within
        :data:`validate.limits.LENGTH_M`.
    spacing : float
        Distance between profile samples, m (the profile is linear between them), within
        the same limits.
    seed : int
        Seed of the random phases (``numpy.random.default_rng``), an integer >= 0.
    n_min, n_max : float
        Spatial frequency band (cycles/m) holding power, within :data:`SPATIAL_FREQUENCY`;
        ISO 8608 uses 0.011–2.83.
    fade_in : float
        Length (m) of a sin² fade-in from zero height at distance 0, so the run starts at
        rest: 0 (none) or within :data:`validate.limits.LENGTH_M`.

    Notes
    -----
    Displacement PSD ``G_d(n) = G_d(n0) (n/n0)^{-2}``, ``n0 = 0.1`` cycles/m, with the class's
    geometric-mean ``G_d(n0) = 16·10⁻⁶·4^k`` m³ for k = 0 (A) … 7 (H). The profile is a sum of
    cosines ``h(x) = Σ √(2 G_d(n_k) Δn) cos(2π n_k x + φ_k)`` with uniform random phases on
    the FFT grid ``n_k = k/(N Δx)``, evaluated by an inverse real FFT.

    References
    ----------
    ISO 8608:2016, Mechanical vibration — Road surface profiles — Reporting of measured data.
    """

    road_class: str = field(
        metadata=declare("ISO 8608 road class", kind="choice", choices=tuple(ISO8608_CLASSES))
    )
    length: float = field(
        default=500.0, metadata=declare("profile length", "L", "m", limit=LENGTH_M, uncertain=False)
    )
    spacing: float = field(
        default=0.05, metadata=declare("sample spacing", "Δx", "m", limit=LENGTH_M, uncertain=False)
    )
    seed: int = field(default=0, metadata=declare("random seed", kind="integer", zero=True))
    n_min: float = field(
        default=0.011,
        metadata=declare(
            "lowest spatial frequency",
            "n_min",
            "cycles/m",
            limit=SPATIAL_FREQUENCY,
            uncertain=False,
        ),
    )
    n_max: float = field(
        default=2.83,
        metadata=declare(
            "highest spatial frequency",
            "n_max",
            "cycles/m",
            limit=SPATIAL_FREQUENCY,
            uncertain=False,
        ),
    )
    fade_in: float = field(
        default=2.0,
        metadata=declare("fade-in length", "L_f", "m", limit=LENGTH_M, zero=True, uncertain=False),
    )
    _x: np.ndarray = field(init=False, repr=False)
    _h: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        cls_ = str(self.road_class).strip().upper()
        if len(cls_) != 1 or cls_ not in ISO8608_CLASSES:
            msg = f"ISO8608Road.road_class must be one of A..H, got {self.road_class!r}"
            raise ModelError(msg)
        object.__setattr__(self, "road_class", cls_)
        check_declared(self)
        if self.n_max <= self.n_min:
            msg = f"ISO8608Road: n_max ({self.n_max}) must exceed n_min ({self.n_min})"
            raise ModelError(msg)
        check_samples(self.length / self.spacing + 1, "ISO8608Road: the profile", error=ModelError)
        n = round(self.length / self.spacing) + 1
        if n < 16:
            msg = f"ISO8608Road: length/spacing gives {n} samples; give at least 16"
            raise ModelError(msg)
        rng = np.random.default_rng(self.seed)
        freqs = np.fft.rfftfreq(n, d=self.spacing)
        dn = 1.0 / (n * self.spacing)
        band = (freqs >= self.n_min) & (freqs <= self.n_max) & (freqs > 0)
        band[-1] = band[-1] and (n % 2 == 1)  # no power at the Nyquist bin of an even grid
        amp = np.zeros_like(freqs)
        amp[band] = np.sqrt(2.0 * self.psd(freqs[band]) * dn)
        phase = rng.uniform(0.0, 2.0 * np.pi, size=freqs.size)
        h = np.fft.irfft(amp * np.exp(1j * phase) * n / 2.0, n=n)
        x = np.arange(n) * self.spacing
        if self.fade_in > 0:
            h = h * np.where(x < self.fade_in, np.sin(0.5 * np.pi * x / self.fade_in) ** 2, 1.0)
        h = h - h[0]
        object.__setattr__(self, "_x", x)
        object.__setattr__(self, "_h", h)

    @classmethod
    def describe(cls) -> str:
        return (
            "A random road of ISO 8608 road class A (very good) to H (very poor): heights "
            "with the displacement PSD G_d(n) = G_d(n₀)(n/n₀)⁻², n₀ = 0.1 cycles/m, "
            "G_d(n₀) = 16·10⁻⁶·4^k m³ for k = 0 (A) … 7 (H), between n_min and n_max; a sum "
            "of cosines with random phases drawn from the random seed, sampled every Δx over "
            "the profile length L, linear between samples, faded in from 0 over L_f (sin²); "
            "r(t) = h(Vt) at speed V."
        )

    @property
    def gd_n0(self) -> float:
        """The class's G_d(n0) in m³ (16e-6·4^k)."""
        return 16e-6 * 4.0 ** ISO8608_CLASSES.index(self.road_class)

    def psd(self, n: np.ndarray) -> np.ndarray:
        """The class's displacement PSD G_d(n) = G_d(n0)(n/0.1)^-2 in m³ (n in cycles/m)."""
        return self.gd_n0 * (np.asarray(n, dtype=float) / 0.1) ** -2.0

    @property
    def profile(self) -> tuple[np.ndarray, np.ndarray]:
        """The generated (distance, height) samples, m."""
        return self._x.copy(), self._h.copy()

    @property
    def extent(self) -> float:
        return float(self._x[-1])

    @property
    def end_height(self) -> float:
        return float(self._h[-1])

    @property
    def max_distance(self) -> float:
        return float(self._x[-1])

    @property
    def max_step_length(self) -> float:
        return self.spacing

    @property
    def resolve_length(self) -> None:
        return None

    def elevation(self, x: np.ndarray) -> np.ndarray:
        """Road height (m) at distances ``x`` (m), zero before 0."""
        x = np.asarray(x, dtype=float)
        return np.where(x < 0.0, 0.0, np.interp(x, self._x, self._h))

    def slope(self, x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        g = np.diff(self._h) / self.spacing
        i = np.clip(np.floor(x / self.spacing).astype(int), 0, g.size - 1)
        return np.where((x < 0.0) | (x > self._x[-1]), 0.0, g[i])
