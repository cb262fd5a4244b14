"""Vehicle parameter objects (the quarter car and the 7-DOF full car) and the parameter metadata.

Both parameter objects are frozen, keyword-only dataclasses validated on construction; a bad
value raises :class:`~validate.errors.ModelError` naming the field, the value and what would
work. All values are SI (kg, kg·m², m, N/m, N·s/m, N·m/rad).

Every vehicle parameter is declared once, in :data:`VEHICLE_PARAMETERS`: its manifest key, label,
SI unit and the magnitudes a manifest may give (:mod:`validate.limits`). The models' checks,
the manifest's ``[vehicle]`` and ``[full_car]`` sections, calibration and the report read it
from there (``QuarterCarParams.parameters()``, ``FullCarParams.parameters()``). Roads declare
theirs as :class:`Parameter` metadata on their fields (:mod:`validate.model.road`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import MISSING, Field, dataclass, fields, replace
from typing import Any, Literal

from validate.errors import ModelError
from validate.limits import (
    DAMPING_N_S_M,
    INERTIA_KG_M2,
    MASS_KG,
    ROLL_STIFFNESS_N_M_RAD,
    STIFFNESS_N_M,
    VEHICLE_LENGTH_M,
    Range,
)
from validate.units import STANDARD_GRAVITY

__all__ = [
    "SEED_ANTI_ROLL_AS_PRINTED",
    "STANDARD_GRAVITY",
    "VEHICLE_PARAMETERS",
    "FullCarParams",
    "Kind",
    "Parameter",
    "QuarterCarParams",
    "check_finite",
    "check_non_negative",
    "check_positive",
]

Kind = Literal["number", "integer", "flag", "choice", "file"]
"""What a parameter's value is: a real number, an integer, true/false, one of ``choices``, or
a file inside the campaign folder."""


@dataclass(frozen=True, kw_only=True)
class Parameter:
    """What is known about one model or road parameter, declared once.

    Parameters
    ----------
    name : str
        Manifest key and keyword of the constructor (``suspension_stiffness``).
    quantity : str
        What it is, in words (``suspension stiffness``).
    symbol : str
        Its symbol in the equations (``k_s``), or empty.
    unit : str
        SI unit (``N/m``); empty for a dimensionless value, a flag or a file.
    limit : Range or None
        Magnitudes a manifest may give (one of :mod:`validate.limits`); roads check it on
        construction as well.
    zero : bool
        0 is allowed (no damping, no anti-roll bar, a trapezoid without plateau).
    signed : bool
        Negative values are allowed (a bump height: negative for a dip); 0 is not, unless
        ``zero``.
    kind : {"number", "integer", "flag", "choice", "file"}
        See :data:`Kind`.
    choices : tuple of str
        The values a ``choice`` may take.
    default : float, int, bool, str or None
        The value used when the manifest omits the key; None: the key is required.
    in_quarter_graph, in_full_graph : str
        Its parameter in the built-in bond graph ``builtin:quarter-car`` (the seed's element
        numbers, ``K6``) and ``builtin:full-car`` (``ks``); empty when that model lacks it.
    uncertain : bool
        ``[uncertainty]`` may name it: a physical quantity known to some accuracy (False for
        what only picks a generated realisation, a random road's length or band: changing
        it draws another road, which is no sensitivity).
    """

    name: str
    quantity: str
    symbol: str = ""
    unit: str = ""
    limit: Range | None = None
    zero: bool = False
    signed: bool = False
    kind: Kind = "number"
    choices: tuple[str, ...] = ()
    default: float | int | bool | str | None = None
    in_quarter_graph: str = ""
    in_full_graph: str = ""
    uncertain: bool = True

    @property
    def label(self) -> str:
        """``"suspension stiffness k_s"``: the quantity and its symbol, for reports."""
        return f"{self.quantity} {self.symbol}".strip()

    @property
    def required(self) -> bool:
        """True when the parameter has no default."""
        return self.default is None

    def declared_by(self, f: Field[Any]) -> Parameter:
        """This parameter named after the dataclass field ``f``, with the field's default."""
        default = None if f.default is MISSING else f.default
        return replace(self, name=f.name, default=default)


def _table(*parameters: Parameter) -> dict[str, Parameter]:
    return {p.name: p for p in parameters}


VEHICLE_PARAMETERS: Mapping[str, Parameter] = _table(
    Parameter(
        name="sprung_mass",
        in_quarter_graph="M3",
        in_full_graph="ms",
        quantity="sprung mass",
        symbol="M_s",
        unit="kg",
        limit=MASS_KG,
    ),
    Parameter(
        name="unsprung_mass",
        in_quarter_graph="M9",
        in_full_graph="mus",
        quantity="unsprung mass",
        symbol="M_us",
        unit="kg",
        limit=MASS_KG,
    ),
    Parameter(
        name="suspension_stiffness",
        in_quarter_graph="K6",
        in_full_graph="ks",
        quantity="suspension stiffness",
        symbol="k_s",
        unit="N/m",
        limit=STIFFNESS_N_M,
    ),
    Parameter(
        name="suspension_damping",
        in_quarter_graph="R7",
        in_full_graph="bs",
        quantity="suspension damping",
        symbol="b_s",
        unit="N·s/m",
        limit=DAMPING_N_S_M,
        zero=True,
    ),
    Parameter(
        name="tire_stiffness",
        in_quarter_graph="K11",
        in_full_graph="kt",
        quantity="tire stiffness",
        symbol="k_t",
        unit="N/m",
        limit=STIFFNESS_N_M,
    ),
    Parameter(
        name="pitch_inertia",
        in_full_graph="Jp",
        quantity="pitch inertia",
        symbol="J_p",
        unit="kg·m²",
        limit=INERTIA_KG_M2,
    ),
    Parameter(
        name="roll_inertia",
        in_full_graph="Jr",
        quantity="roll inertia",
        symbol="J_r",
        unit="kg·m²",
        limit=INERTIA_KG_M2,
    ),
    Parameter(
        name="cg_to_front",
        in_full_graph="a",
        quantity="CG to front axle",
        symbol="a",
        unit="m",
        limit=VEHICLE_LENGTH_M,
    ),
    Parameter(
        name="cg_to_rear",
        in_full_graph="b",
        quantity="CG to rear axle",
        symbol="b",
        unit="m",
        limit=VEHICLE_LENGTH_M,
    ),
    Parameter(
        name="track",
        in_full_graph="w",
        quantity="track width",
        symbol="w",
        unit="m",
        limit=VEHICLE_LENGTH_M,
    ),
    Parameter(
        name="anti_roll_front",
        in_full_graph="kaf",
        quantity="front anti-roll bar",
        unit="N·m/rad",
        limit=ROLL_STIFFNESS_N_M_RAD,
        zero=True,
    ),
    Parameter(
        name="anti_roll_rear",
        in_full_graph="kar",
        quantity="rear anti-roll bar",
        unit="N·m/rad",
        limit=ROLL_STIFFNESS_N_M_RAD,
        zero=True,
    ),
    Parameter(
        name="cg_height",
        quantity="CG height",
        symbol="h",
        unit="m",
        limit=VEHICLE_LENGTH_M,
        zero=True,
    ),
    Parameter(
        name="wheelbase", quantity="wheelbase", symbol="a + b", unit="m", limit=VEHICLE_LENGTH_M
    ),
)
"""Every vehicle parameter by name: the fields of :class:`QuarterCarParams` and
:class:`FullCarParams` (the two share the quarter car's five) and ``wheelbase``, an optional
``[vehicle]`` key (the speed from the axle hits; :attr:`FullCarParams.wheelbase` is a + b).
Defaults are the dataclass fields' (``QuarterCarParams.parameters()`` fills them in)."""


SEED_ANTI_ROLL_AS_PRINTED = 1.5e6
"""The seed's Table 5.1 anti-roll bar stiffness as printed ("1.5 x 10^6 N/m").

Read here as N·m/rad of torsional (roll) stiffness for the whole car, split equally between
the front and rear axle. It is implausibly stiff: the four springs alone give
``4 k_s (w/2)^2 = 35.3 kN·m/rad`` of roll stiffness and the four tires ``356 kN·m/rad``, so the
printed bar would be ~42 times the springs and ~4 times the tires (a typical passenger-car
bar is 10–60 kN·m/rad per axle). Read as a linear rate in N/m at the wheel it would be
~100 times the suspension spring, which is even less plausible. It only matters when the two
tracks see different inputs (a bump under one track); pass a realistic value to
:meth:`FullCarParams.xuv500` for one-track studies.
"""


def check_finite(owner: str, name: str, value: Any) -> float:
    """Return ``value`` as a float, or raise ModelError if it is not a finite real number."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        msg = f"{owner}.{name} must be a real number, got {value!r}"
        raise ModelError(msg) from None
    if not math.isfinite(x):
        msg = f"{owner}.{name} must be finite, got {value!r}; give a finite value"
        raise ModelError(msg)
    return x


def check_positive(owner: str, name: str, value: Any, unit: str = "") -> float:
    """Return ``value`` as a float, or raise ModelError unless it is finite and > 0."""
    x = check_finite(owner, name, value)
    if x <= 0.0:
        msg = f"{owner}.{name} must be > 0 {unit}, got {value!r}; give a positive value".replace(
            "  ", " "
        )
        raise ModelError(msg)
    return x


def check_non_negative(owner: str, name: str, value: Any, unit: str = "") -> float:
    """Return ``value`` as a float, or raise ModelError unless it is finite and >= 0."""
    x = check_finite(owner, name, value)
    if x < 0.0:
        msg = (
            f"{owner}.{name} must be >= 0 {unit}, got {value!r}; "
            "give zero (none) or a positive value"
        ).replace("  ", " ")
        raise ModelError(msg)
    return x


def _declared(cls: type[QuarterCarParams | FullCarParams]) -> tuple[Parameter, ...]:
    """The parameters of ``cls`` from :data:`VEHICLE_PARAMETERS`, in field order."""
    return tuple(VEHICLE_PARAMETERS[f.name].declared_by(f) for f in fields(cls))


def _validate(obj: QuarterCarParams | FullCarParams) -> None:
    """Check every field: a finite number, > 0 (or >= 0 where the parameter allows zero)."""
    owner = type(obj).__name__
    for p in obj.parameters():
        value = getattr(obj, p.name)
        if isinstance(value, bool):
            msg = f"{owner}.{p.name} must be a number, got {value!r}"
            raise ModelError(msg)
        check = check_non_negative if p.zero else check_positive
        object.__setattr__(obj, p.name, check(owner, p.name, value, p.unit))


@dataclass(frozen=True, kw_only=True)
class QuarterCarParams:
    """Parameters of the two-mass quarter-car model.

    Parameters
    ----------
    sprung_mass : float
        Body mass carried by this wheel, M_s (M3 in the seed's bond graph), kg, > 0.
    unsprung_mass : float
        Wheel, hub and brake mass, M_us (M9), kg, > 0.
    suspension_stiffness : float
        Suspension spring rate at the wheel, k_s (K6), N/m, > 0.
    suspension_damping : float
        Damper coefficient at the wheel, b_s (R7), N·s/m, >= 0 (zero: undamped).
    tire_stiffness : float
        Vertical tire stiffness, k_t (K11), N/m, > 0.

    Raises
    ------
    ModelError
        If a value is not a finite number, a mass or stiffness is not positive, or the damping
        is negative.
    """

    sprung_mass: float
    unsprung_mass: float
    suspension_stiffness: float
    suspension_damping: float
    tire_stiffness: float

    def __post_init__(self) -> None:
        _validate(self)

    @classmethod
    def parameters(cls) -> tuple[Parameter, ...]:
        """The declared parameters (:data:`VEHICLE_PARAMETERS`), in field order."""
        return _declared(cls)

    @classmethod
    def seed_table_5_1(cls) -> QuarterCarParams:
        """Return the seed's Table 5.1 values for one quarter of the XUV 500.

        Returns
        -------
        QuarterCarParams
            M_s = 1513 kg / 4 = 378.25 kg, M_us = 38.42 kg, k_s = 14 900 N/m,
            b_s = 475 N·s/m, k_t = 150 000 N/m.

        Notes
        -----
        These are the seed thesis's published values (Table 5.1), not measured or fitted ones;
        the thesis does not state which sprung mass its quarter-car simulation used.
        """
        return cls(
            sprung_mass=1513.0 / 4.0,
            unsprung_mass=38.42,
            suspension_stiffness=14900.0,
            suspension_damping=475.0,
            tire_stiffness=150000.0,
        )

    @property
    def static_tire_load(self) -> float:
        """Static wheel load (M_s + M_us)·g in N, with g = 9.80665 m/s²."""
        return (self.sprung_mass + self.unsprung_mass) * STANDARD_GRAVITY

    def to_dict(self) -> dict[str, float]:
        """Return the parameters as a plain dict (for reports and JSON)."""
        return {f.name: getattr(self, f.name) for f in fields(self)}


@dataclass(frozen=True, kw_only=True)
class FullCarParams:
    """Parameters of the 7-DOF full car: body bounce, pitch and roll plus four wheels.

    Parameters
    ----------
    sprung_mass : float
        Body mass m_s, kg.
    pitch_inertia : float
        Body pitch moment of inertia about the CG, J_p, kg·m².
    roll_inertia : float
        Body roll moment of inertia about the CG, J_r, kg·m².
    cg_to_front : float
        Horizontal distance from the CG to the front axle, a, m.
    cg_to_rear : float
        Horizontal distance from the CG to the rear axle, b, m.
    track : float
        Track width w (left to right wheel centres), m.
    unsprung_mass : float
        Unsprung mass per corner, kg.
    suspension_stiffness : float
        Spring rate per corner at the wheel, N/m.
    suspension_damping : float
        Damper coefficient per corner, N·s/m, >= 0.
    tire_stiffness : float
        Vertical tire stiffness per corner, N/m.
    anti_roll_front, anti_roll_rear : float
        Torsional stiffness of the front and rear anti-roll bar, N·m/rad, >= 0: the bar resists
        the roll of the body relative to the axle, ``(δ_L − δ_R)/w``.
    cg_height : float
        CG height above the road, m (informational: a vertical ride model has no
        longitudinal or lateral load transfer).

    Raises
    ------
    ModelError
        If a value is not a finite number, or a mass, inertia, length or stiffness is not
        positive (damping and anti-roll stiffness may be zero).
    """

    sprung_mass: float
    pitch_inertia: float
    roll_inertia: float
    cg_to_front: float
    cg_to_rear: float
    track: float
    unsprung_mass: float
    suspension_stiffness: float
    suspension_damping: float
    tire_stiffness: float
    anti_roll_front: float = 0.0
    anti_roll_rear: float = 0.0
    cg_height: float = 0.55

    def __post_init__(self) -> None:
        _validate(self)

    @classmethod
    def parameters(cls) -> tuple[Parameter, ...]:
        """The declared parameters (:data:`VEHICLE_PARAMETERS`), in field order."""
        return _declared(cls)

    @classmethod
    def xuv500(cls, *, anti_roll_stiffness: float = SEED_ANTI_ROLL_AS_PRINTED) -> FullCarParams:
        """Return the seed's Table 5.1 values for the XUV 500.

        Parameters
        ----------
        anti_roll_stiffness : float
            Total anti-roll stiffness in N·m/rad, split equally between the axles. Defaults
            to the seed's printed 1.5e6 (see :data:`SEED_ANTI_ROLL_AS_PRINTED` for why that is
            implausible; it has no effect on a bump across both tracks).

        Returns
        -------
        FullCarParams
            a = 1.17 m, b = 1.68 m, h = 0.55 m, w = 1.54 m, m_s = 1513 kg,
            J_r = 637.26 kg·m², J_p = 2443.26 kg·m², 38.42 kg unsprung, k_t = 150 000 N/m,
            k_s = 14 900 N/m and b_s = 475 N·s/m per corner.

        Notes
        -----
        These are the seed thesis's published values, not measured ones.
        """
        return cls(
            sprung_mass=1513.0,
            pitch_inertia=2443.26,
            roll_inertia=637.26,
            cg_to_front=1.17,
            cg_to_rear=1.68,
            track=1.54,
            unsprung_mass=38.42,
            suspension_stiffness=14900.0,
            suspension_damping=475.0,
            tire_stiffness=150000.0,
            anti_roll_front=anti_roll_stiffness / 2.0,
            anti_roll_rear=anti_roll_stiffness / 2.0,
            cg_height=0.55,
        )

    @property
    def wheelbase(self) -> float:
        """Wheelbase a + b in m: the rear wheels meet a bump (a + b)/V after the front."""
        return self.cg_to_front + self.cg_to_rear

    def corner_sprung_mass(self, corner: Literal["front", "rear", "average"]) -> float:
        """Static share of the body mass on one wheel of an axle, kg.

        ``front``: m_s·b/(2(a+b)); ``rear``: m_s·a/(2(a+b)); ``average``: m_s/4 (the seed's
        quarter car).
        """
        if corner == "front":
            return self.sprung_mass * self.cg_to_rear / (2.0 * self.wheelbase)
        if corner == "rear":
            return self.sprung_mass * self.cg_to_front / (2.0 * self.wheelbase)
        if corner == "average":
            return self.sprung_mass / 4.0
        msg = f"corner must be 'front', 'rear' or 'average', got {corner!r}"
        raise ModelError(msg)

    def static_tire_loads(self) -> dict[str, float]:
        """Static wheel load per corner (``fl``, ``fr``, ``rl``, ``rr``) in N, g = 9.80665."""
        g = STANDARD_GRAVITY
        front = (self.corner_sprung_mass("front") + self.unsprung_mass) * g
        rear = (self.corner_sprung_mass("rear") + self.unsprung_mass) * g
        return {"fl": front, "fr": front, "rl": rear, "rr": rear}

    def quarter_car(
        self, corner: Literal["front", "rear", "average"] = "average"
    ) -> QuarterCarParams:
        """Return the quarter car of one corner (``average`` uses m_s/4, as the seed does)."""
        return QuarterCarParams(
            sprung_mass=self.corner_sprung_mass(corner),
            unsprung_mass=self.unsprung_mass,
            suspension_stiffness=self.suspension_stiffness,
            suspension_damping=self.suspension_damping,
            tire_stiffness=self.tire_stiffness,
        )

    def to_dict(self) -> dict[str, float]:
        """Return the parameters as a plain dict (for reports and JSON)."""
        return {f.name: getattr(self, f.name) for f in fields(self)}
