"""ISO 8608 random road profiles of class A–H."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from validate.errors import ModelError
from validate.limits import LENGTH_M, check_range, check_samples
from validate.model.params import check_non_negative, check_positive
from validate.model.road import Road

__all__ = ["ISO8608_CLASSES", "ISO8608Road"]

ISO8608_CLASSES = "ABCDEFGH"


@dataclass(frozen=True, eq=False)
class ISO8608Road(Road):
    """A random road of ISO 8608 class A–H, generated reproducibly from a seed.

    Parameters
    ----------
    road_class : str
        ``"A"`` (very good) to ``"H"`` (very poor).
    length : float
        Profile length, m (must cover speed × duration).
    spacing : float
        Distance between profile samples, m (the profile is linear between them).
    seed : int
        Seed of the random phases (``numpy.random.default_rng``).
    n_min, n_max : float
        Spatial frequency band (cycles/m) holding power; ISO 8608 uses 0.011–2.83.
    fade_in : float
        Length (m) of a sin² fade-in from zero height at distance 0, so the run starts at rest.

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

    road_class: str
    length: float = 500.0
    spacing: float = 0.05
    seed: int = 0
    n_min: float = 0.011
    n_max: float = 2.83
    fade_in: float = 2.0
    _x: np.ndarray = field(init=False, repr=False)
    _h: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        cls_ = str(self.road_class).strip().upper()
        if len(cls_) != 1 or cls_ not in ISO8608_CLASSES:
            msg = f"ISO8608Road.road_class must be one of A..H, got {self.road_class!r}"
            raise ModelError(msg)
        object.__setattr__(self, "road_class", cls_)
        for name in ("length", "spacing", "n_min", "n_max"):
            object.__setattr__(self, name, check_positive("ISO8608Road", name, getattr(self, name)))
        object.__setattr__(
            self, "fade_in", check_non_negative("ISO8608Road", "fade_in", self.fade_in, "m")
        )
        if self.n_max <= self.n_min:
            msg = f"ISO8608Road: n_max ({self.n_max}) must exceed n_min ({self.n_min})"
            raise ModelError(msg)
        for name in ("length", "spacing"):
            check_range(getattr(self, name), LENGTH_M, f"ISO8608Road.{name}", error=ModelError)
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
