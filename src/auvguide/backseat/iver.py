"""Iver Remote Helm (UVC) sentences as typed messages: parse and format (sans-IO).

Two layers, so that units are never guessed:

1. **Wire messages** (this module's dataclasses) hold each field exactly as the sentence carries it,
   in the sentence's own unit (``heading_deg``, ``speed_kn``, ``altimeter_ft`` ...). ``format_message``
   then ``parse`` is the identity for every message whose floats are at the field's resolution
   (``decimals`` of its :class:`Field`), which the property tests check. Empty fields are ``None``.
2. **SI conversion** (:class:`IverConfig` and the ``*_si`` functions at the bottom) turns wire
   messages into SI values and back. The version and unit choices live in :class:`IverConfig`:
   ``$OMS`` depth is in feet for Remote Helm major version < 5 and metres for >= 5 (Goby3
   ``iver_driver.cpp``); ``$OSI`` depth from surface and ``$C`` depth are in feet (Goby3, PeRL).

:func:`parse` never raises: it returns a message or a :class:`~auvguide.backseat.nmea.Garbage`
naming the reason (bad checksum, truncated, unknown id, non-ASCII, malformed field, absurd value).
Field lists and their sources (open-source Iver drivers): ``docs/backseat.md``, "The protocol".
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Any, ClassVar, NamedTuple

from auvguide.backseat.nmea import Garbage, frame_line, unframe
from auvguide.core.angles import wrap
from auvguide.core.errors import ConfigError

FOOT = 0.3048
"""m per international foot."""
KNOT = 1852.0 / 3600.0
"""m/s per knot."""

_INF = math.inf
_BAD_STR = set(",*$")


@dataclass(frozen=True)
class Field:
    """One wire field: ``kind`` is ``f`` (float), ``i`` (int), ``s`` (text) or ``hex5`` (five bytes).

    ``decimals`` is the largest number of decimals written for a float (trailing zeros are dropped,
    one decimal is always kept). ``lo``/``hi`` is the physical range; a parsed value outside it is
    ``absurd``. ``choices`` restricts text fields. ``optional`` fields may be empty (``None``).
    """

    name: str
    kind: str
    decimals: int = 0
    lo: float = -_INF
    hi: float = _INF
    choices: tuple[str, ...] | None = None
    optional: bool = False


def fmt_float(x: float, decimals: int) -> str:
    """``x`` with at most ``decimals`` decimals, trailing zeros dropped but one decimal kept."""
    s = f"{x:.{decimals}f}"
    if decimals > 0:
        s = s.rstrip("0")
        if s.endswith("."):
            s += "0"
    if s in ("-0.0", "-0"):
        s = s[1:]
    return s


_INT_RE = re.compile(r"^[+-]?\d+$")
_FLOAT_RE = re.compile(r"^[+-]?(\d+(\.\d*)?|\.\d+)([eE][+-]?\d+)?$")
_HEX5_RE = re.compile(r"^[0-9A-Fa-f]{10}$")


class _FieldError(Exception):
    def __init__(self, reason: str, detail: str):
        self.reason = reason
        self.detail = detail


def _parse_field(f: Field, text: str) -> Any:
    if text == "":
        if f.optional:
            return None
        raise _FieldError("truncated", f"{f.name} is empty")
    if f.kind == "f":
        if not _FLOAT_RE.match(text):
            raise _FieldError("malformed", f"{f.name}={text!r} is not a number")
        if len(text) > 40:
            raise _FieldError("absurd", f"{f.name} has {len(text)} characters")
        v = float(text)
        if not math.isfinite(v) or not (f.lo <= v <= f.hi):
            raise _FieldError("absurd", f"{f.name}={text} outside [{f.lo}, {f.hi}]")
        return v
    if f.kind == "i":
        if not _INT_RE.match(text):
            raise _FieldError("malformed", f"{f.name}={text!r} is not an integer")
        if len(text) > 19:  # no field needs more; int() of > 4300 digits would even raise
            raise _FieldError("absurd", f"{f.name} has {len(text)} digits")
        v = int(text)
        if not (f.lo <= v <= f.hi):
            raise _FieldError("absurd", f"{f.name}={text} outside [{f.lo}, {f.hi}]")
        return v
    if f.kind == "hex5":
        if not _HEX5_RE.match(text):
            raise _FieldError("malformed", f"{f.name}={text!r} is not ten hex digits")
        return tuple(int(text[2 * i : 2 * i + 2], 16) for i in range(5))
    if f.choices is not None and text not in f.choices:
        raise _FieldError("malformed", f"{f.name}={text!r} not one of {f.choices}")
    return text


def _format_field(f: Field, v: Any) -> str:
    if v is None:
        if f.optional:
            return ""
        raise ConfigError(f.name, "is required")
    if f.kind == "f":
        x = float(v)
        if not math.isfinite(x) or not (f.lo <= x <= f.hi):
            raise ConfigError(f.name, f"{x!r} outside [{f.lo}, {f.hi}]")
        return fmt_float(x, f.decimals)
    if f.kind == "i":
        if isinstance(v, bool) or int(v) != v or not (f.lo <= int(v) <= f.hi):
            raise ConfigError(f.name, f"{v!r} must be an integer in [{f.lo}, {f.hi}]")
        return str(int(v))
    if f.kind == "hex5":
        b = tuple(v)
        if len(b) != 5 or any((not isinstance(x, int)) or not 0 <= x <= 255 for x in b):
            raise ConfigError(f.name, f"{v!r} must be five integers 0..255")
        return "".join(f"{x:02X}" for x in b)
    s = str(v)
    if any(c in _BAD_STR or not (0x20 <= ord(c) < 0x7F) for c in s):
        raise ConfigError(f.name, f"{s!r} contains ',', '*', '$' or a non-printable character")
    if f.choices is not None and s not in f.choices:
        raise ConfigError(f.name, f"{s!r} not one of {f.choices}")
    return s


class Message:
    """Base of the comma-separated Iver sentences. Subclasses set ``ID`` and ``FIELDS``.

    ``MIN_FIELDS`` fields must be present (fewer is ``truncated``); fields past ``FIELDS`` go to the
    ``extra`` tuple of messages that declare one (``HAS_EXTRA``), and are ``malformed`` otherwise.
    """

    ID: ClassVar[str]
    FIELDS: ClassVar[tuple[Field, ...]]
    MIN_FIELDS: ClassVar[int | None] = None
    HAS_EXTRA: ClassVar[bool] = False

    def body(self) -> str:
        parts = [_format_field(f, getattr(self, f.name)) for f in self.FIELDS]
        if self.HAS_EXTRA:
            parts += [_format_field(Field("extra", "s", optional=True), x) for x in self.extra]
        return ",".join([self.ID] + parts)

    def check(self) -> None:
        """Cross-field checks after parsing; raise ``_FieldError`` (override where needed)."""

    @classmethod
    def from_parts(cls, parts: list[str]):
        nmin = len(cls.FIELDS) if cls.MIN_FIELDS is None else cls.MIN_FIELDS
        if len(parts) < nmin:
            raise _FieldError("truncated", f"{cls.ID} has {len(parts)} fields, needs {nmin}")
        if len(parts) > len(cls.FIELDS) and not cls.HAS_EXTRA:
            raise _FieldError("malformed", f"{cls.ID} has {len(parts)} fields, at most {len(cls.FIELDS)}")
        kw = {}
        for i, f in enumerate(cls.FIELDS):
            kw[f.name] = _parse_field(f, parts[i]) if i < len(parts) else None
        if cls.HAS_EXTRA:
            kw["extra"] = tuple(parts[len(cls.FIELDS) :])
        msg = cls(**kw)
        msg.check()
        return msg


# --------------------------------------------------------------------------------------------------
# UVC -> backseat
# --------------------------------------------------------------------------------------------------

FINS_NEUTRAL = (128, 128, 128, 128, 128)


@dataclass(frozen=True)
class OSI(Message):
    """``$OSI`` state (Goby3 field numbers 1-15; later fields kept verbatim in ``extra``).

    ``depth_dfs``: corrected depth from surface in :attr:`IverConfig.osi_depth_unit` (feet per Goby3).
    ``dist_to_next`` and ``remaining_time`` are carried in the unit UVC reports (not confirmed by a
    public source; the driver does not use them).
    """

    ID: ClassVar[str] = "OSI"
    FIELDS: ClassVar[tuple[Field, ...]] = (
        Field("fins", "hex5"),
        Field("mode", "s"),
        Field("next_wp", "i", lo=-1, hi=100000, optional=True),
        Field("lat_deg", "f", 8, -90.0, 90.0, optional=True),
        Field("lon_deg", "f", 8, -180.0, 180.0, optional=True),
        Field("speed_kn", "f", 2, -20.0, 20.0, optional=True),
        Field("dist_to_next", "f", 2, -1.0, 1e8, optional=True),
        Field("error_state", "s", optional=True),
        Field("altimeter_ft", "f", 2, -1000.0, 30000.0, optional=True),
        Field("park_time", "s", optional=True),
        Field("mag_decl_deg", "f", 2, -180.0, 180.0, optional=True),
        Field("mission_name", "s", optional=True),
        Field("remaining_time", "f", 1, -1e8, 1e8, optional=True),
        Field("true_heading_deg", "f", 2, 0.0, 360.0, optional=True),
        Field("depth_dfs", "f", 2, -100.0, 30000.0, optional=True),
    )
    MIN_FIELDS: ClassVar[int] = 15
    HAS_EXTRA: ClassVar[bool] = True
    fins: tuple[int, int, int, int, int] = FINS_NEUTRAL
    mode: str = "N"
    next_wp: int | None = None
    lat_deg: float | None = None
    lon_deg: float | None = None
    speed_kn: float | None = None
    dist_to_next: float | None = None
    error_state: str | None = "N"
    altimeter_ft: float | None = None
    park_time: str | None = "P0"
    mag_decl_deg: float | None = None
    mission_name: str | None = None
    remaining_time: float | None = None
    true_heading_deg: float | None = None
    depth_dfs: float | None = None
    extra: tuple[str, ...] = ()


@dataclass(frozen=True)
class Compass:
    """``$C<heading>P<pitch>R<roll>T<temp>D<depth>`` (no commas). Degrees, deg C, depth in feet."""

    ID: ClassVar[str] = "C"
    heading_deg: float
    pitch_deg: float
    roll_deg: float
    temp_c: float
    depth_ft: float

    _SPECS: ClassVar[tuple[Field, ...]] = (
        Field("heading_deg", "f", 2, 0.0, 360.0),
        Field("pitch_deg", "f", 2, -90.0, 90.0),
        Field("roll_deg", "f", 2, -180.0, 180.0),
        Field("temp_c", "f", 2, -10.0, 60.0),
        Field("depth_ft", "f", 2, -100.0, 30000.0),
    )
    _RE: ClassVar[re.Pattern] = re.compile(r"^C([^PRTD]*)P([^PRTD]*)R([^PRTD]*)T([^PRTD]*)D([^PRTD]*)$")

    def body(self) -> str:
        letters = "CPRTD"
        return "".join(l + _format_field(f, getattr(self, f.name)) for l, f in zip(letters, self._SPECS))

    @classmethod
    def from_body(cls, body: str) -> "Compass":
        m = cls._RE.match(body)
        if not m:
            raise _FieldError("truncated" if not body.count("D") else "malformed", "compass string is not C..P..R..T..D..")
        vals = [_parse_field(f, m.group(i + 1)) for i, f in enumerate(cls._SPECS)]
        return cls(*vals)


@dataclass(frozen=True)
class GPRMC(Message):
    """Standard NMEA RMC. Positions as on the wire (``ddmm.mmmmm`` and hemisphere letters);
    :attr:`lat_deg` / :attr:`lon_deg` give signed decimal degrees; :meth:`from_degrees` builds one."""

    ID: ClassVar[str] = "GPRMC"
    FIELDS: ClassVar[tuple[Field, ...]] = (
        Field("utc", "s", optional=True),
        Field("status", "s", choices=("A", "V")),
        Field("lat_ddmm", "f", 5, 0.0, 9000.0, optional=True),
        Field("lat_hemi", "s", choices=("N", "S"), optional=True),
        Field("lon_dddmm", "f", 5, 0.0, 18000.0, optional=True),
        Field("lon_hemi", "s", choices=("E", "W"), optional=True),
        Field("speed_kn", "f", 2, 0.0, 500.0, optional=True),
        Field("course_deg", "f", 2, 0.0, 360.0, optional=True),
        Field("date", "s", optional=True),
        Field("magvar_deg", "f", 2, 0.0, 180.0, optional=True),
        Field("magvar_dir", "s", choices=("E", "W"), optional=True),
    )
    MIN_FIELDS: ClassVar[int] = 9
    HAS_EXTRA: ClassVar[bool] = True
    utc: str | None = None
    status: str = "A"
    lat_ddmm: float | None = None
    lat_hemi: str | None = None
    lon_dddmm: float | None = None
    lon_hemi: str | None = None
    speed_kn: float | None = None
    course_deg: float | None = None
    date: str | None = None
    magvar_deg: float | None = None
    magvar_dir: str | None = None
    extra: tuple[str, ...] = ()

    def check(self) -> None:
        for name, v in (("lat_ddmm", self.lat_ddmm), ("lon_dddmm", self.lon_dddmm)):
            if v is not None and (v % 100.0) >= 60.0:
                raise _FieldError("absurd", f"{name}={v}: minutes >= 60")
        if self.lat_ddmm is not None and self.lat_ddmm > 9000.0:
            raise _FieldError("absurd", "latitude beyond 90 deg")

    @property
    def lat_deg(self) -> float | None:
        if self.lat_ddmm is None or self.lat_hemi is None:
            return None
        d = math.floor(self.lat_ddmm / 100.0)
        v = d + (self.lat_ddmm - 100.0 * d) / 60.0
        return -v if self.lat_hemi == "S" else v

    @property
    def lon_deg(self) -> float | None:
        if self.lon_dddmm is None or self.lon_hemi is None:
            return None
        d = math.floor(self.lon_dddmm / 100.0)
        v = d + (self.lon_dddmm - 100.0 * d) / 60.0
        return -v if self.lon_hemi == "W" else v

    @property
    def valid(self) -> bool:
        return self.status == "A" and self.lat_deg is not None and self.lon_deg is not None

    @classmethod
    def from_degrees(cls, lat_deg: float, lon_deg: float, *, utc: str | None = None, speed_kn: float = 0.0,
                     course_deg: float | None = None, date: str | None = None, status: str = "A") -> "GPRMC":
        def ddmm(v: float) -> float:
            a = abs(v)
            d = math.floor(a)
            m = round((a - d) * 60.0, 5)
            if m >= 60.0:
                d, m = d + 1, 0.0
            return round(100.0 * d + m, 5)

        return cls(utc=utc, status=status, lat_ddmm=ddmm(lat_deg), lat_hemi="S" if lat_deg < 0 else "N",
                   lon_dddmm=ddmm(lon_deg), lon_hemi="W" if lon_deg < 0 else "E",
                   speed_kn=round(speed_kn, 2), course_deg=course_deg, date=date)


@dataclass(frozen=True)
class DVL(Message):
    """``$DVL`` (ACFR UVC interface): body velocities (m/s), distances, depth from surface and
    altitude (m). The units are those the ACFR interface assumes; confirm on the vehicle."""

    ID: ClassVar[str] = "DVL"
    FIELDS: ClassVar[tuple[Field, ...]] = (
        Field("vx_mps", "f", 3, -20.0, 20.0, optional=True),
        Field("vy_mps", "f", 3, -20.0, 20.0, optional=True),
        Field("vz_mps", "f", 3, -20.0, 20.0, optional=True),
        Field("x_dist_m", "f", 2, -1e7, 1e7, optional=True),
        Field("y_dist_m", "f", 2, -1e7, 1e7, optional=True),
        Field("dfs_m", "f", 2, -100.0, 10000.0, optional=True),
        Field("altitude_m", "f", 2, -1000.0, 10000.0, optional=True),
    )
    vx_mps: float | None = None
    vy_mps: float | None = None
    vz_mps: float | None = None
    x_dist_m: float | None = None
    y_dist_m: float | None = None
    dfs_m: float | None = None
    altitude_m: float | None = None


@dataclass(frozen=True)
class OPI(Message):
    """``$OPI`` power: percent, Wh remaining, W, V, A (+ charging), minutes to full/empty, state, leak."""

    ID: ClassVar[str] = "OPI"
    FIELDS: ClassVar[tuple[Field, ...]] = (
        Field("percent", "f", 1, 0.0, 100.0, optional=True),
        Field("remaining_wh", "f", 1, -1e6, 1e6, optional=True),
        Field("power_w", "f", 1, -1e5, 1e5, optional=True),
        Field("volts", "f", 2, 0.0, 1000.0, optional=True),
        Field("current_a", "f", 2, -1000.0, 1000.0, optional=True),
        Field("time_min", "f", 1, -1e6, 1e6, optional=True),
        Field("battery_state", "s", choices=("C", "D", "F"), optional=True),
        Field("leak", "i", lo=0, hi=1, optional=True),
    )
    percent: float | None = None
    remaining_wh: float | None = None
    power_w: float | None = None
    volts: float | None = None
    current_a: float | None = None
    time_min: float | None = None
    battery_state: str | None = None
    leak: int | None = None


ACK_TYPES = {1: "OMSTOP", 2: "OMLOAD", 3: "OMSTART", 4: "OLOGD", 5: "OLOGL", 6: "OPOS", 7: "OJW", 8: "OSD",
             9: "OMS", 10: "OMP", 11: "OPK", 12: "ORWSET", 13: "SRP", 14: "sensor", 15: "ODVL", 16: "OMW",
             17: "OFILE"}


@dataclass(frozen=True)
class ACK(Message):
    """``$ACK``: message type (see :data:`ACK_TYPES`), status (0 ok, 1 error), error number, extras."""

    ID: ClassVar[str] = "ACK"
    FIELDS: ClassVar[tuple[Field, ...]] = (
        Field("msg_type", "i", lo=0, hi=99),
        Field("status", "i", lo=0, hi=1),
        Field("error", "i", lo=0, hi=999, optional=True),
    )
    MIN_FIELDS: ClassVar[int] = 2
    HAS_EXTRA: ClassVar[bool] = True
    msg_type: int = 0
    status: int = 0
    error: int | None = 0
    extra: tuple[str, ...] = ()


# --------------------------------------------------------------------------------------------------
# backseat -> UVC
# --------------------------------------------------------------------------------------------------

OSD_LETTERS = ("G", "C", "S", "P", "Y", "D", "")


@dataclass(frozen=True)
class OSD(Message):
    """``$OSD`` data request: letters G (GPS), C (compass), S (state), P (power), Y (sonde), D (DVL).

    Empty entries are kept (Goby sends ``$OSD,G,C,S,P,,,,``)."""

    ID: ClassVar[str] = "OSD"
    FIELDS: ClassVar[tuple[Field, ...]] = ()
    requests: tuple[str, ...] = ("G", "C", "S", "P", "D")

    def body(self) -> str:
        for r in self.requests:
            if r not in OSD_LETTERS:
                raise ConfigError("requests", f"{r!r} not one of {OSD_LETTERS}")
        return ",".join((self.ID,) + tuple(self.requests))

    @classmethod
    def from_parts(cls, parts: list[str]) -> "OSD":
        for r in parts:
            if r not in OSD_LETTERS:
                raise _FieldError("malformed", f"OSD request {r!r} not one of {OSD_LETTERS}")
        return cls(tuple(parts))


@dataclass(frozen=True)
class OMS(Message):
    """``$OMS`` servo command: heading (deg, [0, 360)), depth (``IverConfig.oms_depth_unit``),
    max pitch (deg), speed (kn), timeout (s, 0-120)."""

    ID: ClassVar[str] = "OMS"
    FIELDS: ClassVar[tuple[Field, ...]] = (
        Field("heading_deg", "f", 1, 0.0, 360.0),
        Field("depth", "f", 2, -10.0, 20000.0),
        Field("max_pitch_deg", "f", 1, 0.0, 90.0),
        Field("speed_kn", "f", 2, 0.0, 20.0),
        Field("timeout_s", "i", lo=0, hi=120),
    )
    heading_deg: float = 0.0
    depth: float = 0.0
    max_pitch_deg: float = 45.0
    speed_kn: float = 0.0
    timeout_s: int = 5


@dataclass(frozen=True)
class OMP(Message):
    """``$OMP`` primitive: five bytes (yaw top, yaw bottom, pitch left, pitch right, motor; 0x80
    neutral), a literal ``00`` and a timeout (s, 0-120)."""

    ID: ClassVar[str] = "OMP"
    FIELDS: ClassVar[tuple[Field, ...]] = (
        Field("fins", "hex5"),
        Field("reserved", "s", choices=("00",)),
        Field("timeout_s", "i", lo=0, hi=120),
    )
    fins: tuple[int, int, int, int, int] = FINS_NEUTRAL
    reserved: str = "00"
    timeout_s: int = 5


@dataclass(frozen=True)
class OMSTART(Message):
    """``$OMSTART``: ignore-GPS, ignore-sounder, ignore-pressure flags (0/1), mission type (0 normal,
    1 SRP), mission file name, SRP mission name (Goby sends it empty)."""

    ID: ClassVar[str] = "OMSTART"
    FIELDS: ClassVar[tuple[Field, ...]] = (
        Field("ignore_gps", "i", lo=0, hi=1),
        Field("ignore_sounder", "i", lo=0, hi=1),
        Field("ignore_pressure", "i", lo=0, hi=1),
        Field("mission_type", "i", lo=0, hi=1),
        Field("mission_name", "s", optional=True),
        Field("srp_name", "s", optional=True),
    )
    MIN_FIELDS: ClassVar[int] = 5
    ignore_gps: int = 0
    ignore_sounder: int = 0
    ignore_pressure: int = 0
    mission_type: int = 0
    mission_name: str | None = None
    srp_name: str | None = None


@dataclass(frozen=True)
class OMSTOP(Message):
    """``$OMSTOP,0``."""

    ID: ClassVar[str] = "OMSTOP"
    FIELDS: ClassVar[tuple[Field, ...]] = (Field("flag", "i", lo=0, hi=1),)
    flag: int = 0


@dataclass(frozen=True)
class OJW(Message):
    """``$OJW``: jump to waypoint number."""

    ID: ClassVar[str] = "OJW"
    FIELDS: ClassVar[tuple[Field, ...]] = (Field("waypoint", "i", lo=0, hi=100000),)
    waypoint: int = 0


MESSAGE_TYPES: dict[str, type] = {
    cls.ID: cls for cls in (OSI, GPRMC, DVL, OPI, ACK, OSD, OMS, OMP, OMSTART, OMSTOP, OJW)
}
AnyMessage = OSI | Compass | GPRMC | DVL | OPI | ACK | OSD | OMS | OMP | OMSTART | OMSTOP | OJW

_COMPASS_START = re.compile(r"^C[-+0-9.]")


def parse(line: bytes | str, *, require_checksum: bool = True) -> AnyMessage | Garbage:
    """One line -> a typed message, or :class:`Garbage` with the reason. Never raises."""
    # a str is encoded as UTF-8: a character beyond ASCII is a non-ASCII byte and rejected, never '?'
    raw = bytes(line) if isinstance(line, (bytes, bytearray)) else str(line).encode("utf-8", "surrogateescape")
    try:
        body = unframe(raw, require_checksum=require_checksum)
        if isinstance(body, Garbage):
            return body
        if _COMPASS_START.match(body):
            return Compass.from_body(body)
        parts = body.split(",")
        cls = MESSAGE_TYPES.get(parts[0])
        if cls is None:
            return Garbage("unknown_id", f"sentence id {parts[0][:16]!r}", bytes(raw))
        return cls.from_parts(parts[1:])
    except _FieldError as exc:
        return Garbage(exc.reason, exc.detail, bytes(raw))
    except Exception as exc:  # pragma: no cover - a codec bug must not stop the loop either
        return Garbage("malformed", f"{type(exc).__name__}: {exc}", bytes(raw))


def format_message(msg: AnyMessage) -> bytes:
    """The wire bytes of ``msg`` (``$...*HH\\r\\n``). Raises ConfigError for an invalid field."""
    return frame_line(msg.body())


# --------------------------------------------------------------------------------------------------
# SI conversion (the unit and version choices)
# --------------------------------------------------------------------------------------------------

_DEPTH_UNITS = {"ft": FOOT, "m": 1.0}


@dataclass(frozen=True)
class IverConfig:
    """Unit and version choices of one vehicle's Remote Helm. Confirm each on the vehicle.

    ``remote_helm_major``: Remote Helm major version; ``$OMS`` depth is in feet below 5, metres from 5.
    ``osi_depth_unit``, ``compass_depth_unit``: unit of ``$OSI`` DFS and ``$C...D`` depth ("ft", "m").
    ``require_checksum``: reject lines without ``*HH``.
    """

    remote_helm_major: int = 5
    osi_depth_unit: str = "ft"
    compass_depth_unit: str = "ft"
    require_checksum: bool = True

    def __post_init__(self):
        if isinstance(self.remote_helm_major, bool) or not isinstance(self.remote_helm_major, int) or not (
            1 <= self.remote_helm_major <= 99
        ):
            raise ConfigError("remote_helm_major", f"must be an integer 1..99, got {self.remote_helm_major!r}")
        if not isinstance(self.require_checksum, bool):
            raise ConfigError("require_checksum", f"must be true or false, got {self.require_checksum!r}")
        for name in ("osi_depth_unit", "compass_depth_unit"):
            if getattr(self, name) not in _DEPTH_UNITS:
                raise ConfigError(name, f"must be 'ft' or 'm', got {getattr(self, name)!r}")

    @property
    def oms_depth_unit(self) -> str:
        return "m" if self.remote_helm_major >= 5 else "ft"

    @property
    def oms_depth_scale(self) -> float:
        """Metres per ``$OMS`` depth unit."""
        return _DEPTH_UNITS[self.oms_depth_unit]


def heading_deg_from_rad(psi: float, decimals: int = 1) -> float:
    """Compass heading in [0, 360) deg from a NED heading (rad), rounded to ``decimals``."""
    h = round(math.degrees(psi) % 360.0, decimals)
    return 0.0 if h >= 360.0 else h


class ServoCommand(NamedTuple):
    """An ``$OMS`` command in SI: heading (rad, wrapped), depth (m), max pitch (rad), speed (m/s), timeout (s)."""

    psi: float
    depth: float
    max_pitch: float
    speed: float
    timeout_s: int


def oms_from_si(cfg: IverConfig, cmd: ServoCommand) -> OMS:
    """Build the wire ``$OMS`` from SI values (clamped into the fields' ranges)."""
    sc = cfg.oms_depth_scale
    return OMS(
        heading_deg=heading_deg_from_rad(cmd.psi),
        depth=round(min(max(cmd.depth / sc, -10.0), 20000.0), 2),
        max_pitch_deg=round(min(max(math.degrees(cmd.max_pitch), 0.0), 90.0), 1),
        speed_kn=round(min(max(cmd.speed / KNOT, 0.0), 20.0), 2),
        timeout_s=int(min(max(cmd.timeout_s, 0), 120)),
    )


def oms_to_si(cfg: IverConfig, oms: OMS) -> ServoCommand:
    return ServoCommand(
        psi=wrap(math.radians(oms.heading_deg)),
        depth=oms.depth * cfg.oms_depth_scale,
        max_pitch=math.radians(oms.max_pitch_deg),
        speed=oms.speed_kn * KNOT,
        timeout_s=oms.timeout_s,
    )


class Attitude(NamedTuple):
    """From ``$C``: heading ``psi``, pitch ``theta``, roll ``phi`` (rad), depth (m), temperature (deg C)."""

    psi: float
    theta: float
    phi: float
    depth: float
    temp_c: float


def compass_to_si(cfg: IverConfig, c: Compass) -> Attitude:
    s = _DEPTH_UNITS[cfg.compass_depth_unit]
    return Attitude(wrap(math.radians(c.heading_deg)), math.radians(c.pitch_deg), math.radians(c.roll_deg),
                    c.depth_ft * s, c.temp_c)


def compass_from_si(cfg: IverConfig, a: Attitude) -> Compass:
    s = _DEPTH_UNITS[cfg.compass_depth_unit]
    return Compass(
        heading_deg=heading_deg_from_rad(a.psi, 2),
        pitch_deg=round(min(max(math.degrees(a.theta), -90.0), 90.0), 2),
        roll_deg=round(min(max(math.degrees(wrap(a.phi)), -180.0), 180.0), 2),
        temp_c=round(min(max(a.temp_c, -10.0), 60.0), 2),
        depth_ft=round(min(max(a.depth / s, -100.0), 30000.0), 2),
    )


def osi_depth_m(cfg: IverConfig, osi: OSI) -> float | None:
    return None if osi.depth_dfs is None else osi.depth_dfs * _DEPTH_UNITS[cfg.osi_depth_unit]


def osi_depth_wire(cfg: IverConfig, depth_m: float) -> float:
    return round(min(max(depth_m / _DEPTH_UNITS[cfg.osi_depth_unit], -100.0), 30000.0), 2)


__all__ = [
    "FOOT", "KNOT", "Field", "Message", "OSI", "Compass", "GPRMC", "DVL", "OPI", "ACK", "OSD", "OMS", "OMP",
    "OMSTART", "OMSTOP", "OJW", "ACK_TYPES", "MESSAGE_TYPES", "FINS_NEUTRAL", "parse", "format_message",
    "IverConfig", "ServoCommand", "Attitude", "oms_from_si", "oms_to_si", "compass_to_si", "compass_from_si",
    "osi_depth_m", "osi_depth_wire", "heading_deg_from_rad", "fmt_float", "Garbage",
]
