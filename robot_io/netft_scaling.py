"""The Net F/T's scaling: counts per force and torque unit, and the units, as its box reports them.

The integers a Net F/T streams (:mod:`robot_io.netft`) are counts of the box's *active
configuration*: ``Fx / counts_per_force`` is a force in that configuration's force unit, and
``Tx / counts_per_torque`` a torque in its torque unit. Both pairs are on the box's web page and
in the XML it serves at ``http://<box>/netftapi2.xml``:

- ``cfgcpf``: counts per force unit; ``cfgcpt``: counts per torque unit;
- ``scfgfu``: the force unit's name (``N``, ``lbf``, ``klbf``, ``kN``, ``kgf``, ``gf``);
- ``scfgtu``: the torque unit's name (``N-m``, ``N-mm``, ``kN-m``, ``lbf-in``, ``lbf-ft``,
  ``kgf-cm``; the box also spells them ``Nm``, ``Nmm``, ``kNm``, ``kg-cm``).

(The numeric codes ``cfgfu``/``cfgtu`` of the same XML are not used.) :func:`fetch_scaling` reads
the XML over HTTP (standard library only, no proxy) and :class:`NetFTScaling` turns counts into
N and N·m: a box set to N·mm with 1,000 counts per N·mm gives a torque of 1,000,000 counts as
1 N·m, not 1,000. A unit not in :data:`FORCE_UNITS` / :data:`TORQUE_UNITS` is refused
(:class:`NetFTUnitError`, naming it) rather than streamed with a guessed scale.
"""

from __future__ import annotations

import http.client
import math
import socket
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np

__all__ = [
    "FORCE_UNITS",
    "HTTP_PORT",
    "TORQUE_UNITS",
    "NetFTError",
    "NetFTScaling",
    "NetFTUnitError",
    "fetch_scaling",
    "netftapi2_url",
    "parse_netftapi2",
]

#: The port of the box's web server.
HTTP_PORT = 80
#: Where the box publishes its configuration.
_XML_PATH = "/netftapi2.xml"
#: The most of the XML read (bytes): the real file is a few kB.
_MAX_XML = 1 << 20

_LBF = 0.45359237 * 9.80665  # N in one pound-force (exact by definition)
#: N per force unit, by the name the box reports in ``scfgfu``.
FORCE_UNITS: dict[str, float] = {
    "N": 1.0,
    "kN": 1000.0,
    "lbf": _LBF,
    "klbf": 1000.0 * _LBF,
    "kgf": 9.80665,
    "gf": 9.80665e-3,
}
#: N·m per torque unit, by the name the box reports in ``scfgtu``.
TORQUE_UNITS: dict[str, float] = {
    "N-m": 1.0,
    "N-mm": 1e-3,
    "kN-m": 1000.0,
    "lbf-in": _LBF * 0.0254,
    "lbf-ft": _LBF * 0.3048,
    "kgf-cm": 9.80665 * 0.01,
}
#: Other spellings of the same torque units (the box's web page writes them without the hyphen).
_TORQUE_ALIASES = {"Nm": "N-m", "Nmm": "N-mm", "kNm": "kN-m", "kg-cm": "kgf-cm"}


class NetFTError(RuntimeError):
    """The Net F/T could not be reached or read (bad host name, socket failure, its
    configuration not readable, closed client)."""


class NetFTUnitError(NetFTError, ValueError):
    """The box reports a force or torque unit this client does not convert."""


def _known_unit(kind: str, unit: str) -> str:
    """The canonical name of a force (``kind="force"``) or torque unit; NetFTUnitError naming
    it otherwise."""
    table = FORCE_UNITS if kind == "force" else TORQUE_UNITS
    name = unit.strip()
    if kind == "torque":
        name = _TORQUE_ALIASES.get(name, name)
    if name not in table:
        raise NetFTUnitError(f"unknown {kind} unit {unit!r} (known: {', '.join(table)})")
    return name


@dataclass(frozen=True)
class NetFTScaling:
    """How the box's counts become N and N·m.

    Attributes:
        counts_per_force: counts per :attr:`force_unit` (the box's ``cfgcpf``).
        counts_per_torque: counts per :attr:`torque_unit` (``cfgcpt``).
        force_unit: a key of :data:`FORCE_UNITS` (``scfgfu``; ``"N"`` for counts set by hand).
        torque_unit: a key of :data:`TORQUE_UNITS` or one of its other spellings (``scfgtu``;
            ``"N-m"`` for counts set by hand); kept in its canonical spelling.
        source: where the figures came from: the URL of the box's XML, or ``"config"``.
    """

    counts_per_force: float
    counts_per_torque: float
    force_unit: str = "N"
    torque_unit: str = "N-m"
    source: str = "config"

    def __post_init__(self) -> None:
        """Check the counts (finite, positive) and the units (known); ValueError naming them."""
        for name in ("counts_per_force", "counts_per_torque"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
                raise ValueError(f"NetFTScaling.{name} must be a finite number > 0 (counts per unit), got {v!r}")
        _known_unit("force", self.force_unit)
        object.__setattr__(self, "torque_unit", _known_unit("torque", self.torque_unit))

    @property
    def counts_per_newton(self) -> float:
        """Counts per N."""
        return self.counts_per_force / FORCE_UNITS[self.force_unit]

    @property
    def counts_per_newton_metre(self) -> float:
        """Counts per N·m."""
        return self.counts_per_torque / TORQUE_UNITS[self.torque_unit]

    def scales(self) -> np.ndarray:
        """The six factors (float64) that turn ``(Fx, Fy, Fz, Tx, Ty, Tz)`` counts into N and N·m."""
        return np.array([1.0 / self.counts_per_newton] * 3 + [1.0 / self.counts_per_newton_metre] * 3)

    def describe(self) -> str:
        """One line for a log, e.g. ``"1000000 counts/N, 1000 counts/N-mm (1e+06 counts/N·m),
        from http://192.168.1.1/netftapi2.xml"``."""
        torque = f"{self.counts_per_torque:g} counts/{self.torque_unit}"
        if self.torque_unit != "N-m":
            torque += f" ({self.counts_per_newton_metre:g} counts/N·m)"
        force = f"{self.counts_per_force:g} counts/{self.force_unit}"
        if self.force_unit != "N":
            force += f" ({self.counts_per_newton:g} counts/N)"
        where = "set by hand" if self.source == "config" else f"from {self.source}"
        return f"{force}, {torque}, {where}"


def netftapi2_url(host: str, http_port: int = HTTP_PORT) -> str:
    """The URL of the box's configuration XML."""
    hostport = host if http_port == HTTP_PORT else f"{host}:{http_port}"
    return f"http://{hostport}{_XML_PATH}"


def parse_netftapi2(text: str | bytes, source: str = "netftapi2.xml") -> NetFTScaling:
    """The scaling in the text of a ``netftapi2.xml`` (``source`` names it in messages).

    Raises:
        NetFTUnitError: ``scfgfu`` or ``scfgtu`` names a unit this client does not convert.
        NetFTError: not XML, or ``cfgcpf``, ``cfgcpt``, ``scfgfu`` or ``scfgtu`` missing, empty
            or (the counts) not a number > 0.
    """
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise NetFTError(f"{source} is not XML ({exc})") from None
    fields: dict[str, str] = {}
    for tag in ("cfgcpf", "cfgcpt", "scfgfu", "scfgtu"):
        el = root if root.tag == tag else root.find(f".//{tag}")
        value = None if el is None else (el.text or "").strip()
        if not value:
            raise NetFTError(f"{source} has no {tag} (counts per unit and units of the active configuration)")
        fields[tag] = value
    counts = {}
    for tag in ("cfgcpf", "cfgcpt"):
        try:
            v = float(fields[tag])
        except ValueError:
            v = math.nan
        if not math.isfinite(v) or v <= 0:
            raise NetFTError(f"{source}: {tag} must be a number > 0, got {fields[tag]!r}")
        counts[tag] = v
    for kind, tag in (("force", "scfgfu"), ("torque", "scfgtu")):
        try:
            _known_unit(kind, fields[tag])
        except NetFTUnitError as exc:
            raise NetFTUnitError(
                f"the Net F/T reports its {kind}s in {fields[tag]!r} ({tag} in {source}), a unit this client "
                f"does not convert to {'N' if kind == 'force' else 'N·m'} (known: "
                f"{', '.join(FORCE_UNITS if kind == 'force' else TORQUE_UNITS)}); choose a known unit on the "
                "box's web page, or set NetFTConfig.counts_per_force and counts_per_torque (counts per N "
                "and per N·m) by hand") from exc
    return NetFTScaling(counts["cfgcpf"], counts["cfgcpt"], fields["scfgfu"], fields["scfgtu"], source=source)


def fetch_scaling(host: str, http_port: int = HTTP_PORT, timeout: float = 2.0) -> NetFTScaling:
    """Read the box's counts per unit and units from its ``netftapi2.xml`` over HTTP.

    Args:
        host: the box's address or host name.
        http_port: its web server's port (80).
        timeout: the longest wait (s) for the connection and for each read.

    Raises:
        NetFTError: no answer within ``timeout`` s, the connection failed, an HTTP status other
            than 200, or the XML lacks the fields (the message names the URL, hence the host).
        NetFTUnitError: the box reports a unit this client does not convert (naming the unit).
    """
    url = netftapi2_url(host, http_port)
    hint = ("; check that it opens in a browser (the box on this subnet: docs/hardware.md section 3), or set "
            "NetFTConfig.counts_per_force and counts_per_torque (counts per N and per N·m) by hand")
    conn = http.client.HTTPConnection(host, http_port, timeout=timeout)
    try:
        conn.request("GET", _XML_PATH, headers={"Accept": "application/xml"})
        resp = conn.getresponse()
        if resp.status != 200:
            raise NetFTError(f"cannot read the Net F/T's counts and units from {url}: HTTP {resp.status} "
                             f"{resp.reason}{hint}")
        body = resp.read(_MAX_XML)
    except (socket.timeout, TimeoutError):
        raise NetFTError(f"cannot read the Net F/T's counts and units from {url}: no answer within "
                         f"{timeout:g} s{hint}") from None
    except (OSError, http.client.HTTPException) as exc:
        raise NetFTError(f"cannot read the Net F/T's counts and units from {url}: {exc}{hint}") from None
    finally:
        conn.close()
    return parse_netftapi2(body, source=url)
