"""Where the ATI Net F/T is and how to read it: :class:`NetFTConfig`, and the box's address.

Network setup (what the authors used):

- The Net F/T answers at **192.168.1.1** (:data:`NETFT_HOST`, its factory address; change it on
  its web page). Give the computer a static address on that subnet, e.g. ``192.168.1.100/24``
  (``sudo ip addr add 192.168.1.100/24 dev eth0``, or a NetworkManager profile), and check that
  ``http://192.168.1.1`` opens the sensor's web page.
- RDT is UDP to port **49152** (:data:`RDT_PORT`) on the sensor; the records come back to the
  port the request was sent from. A firewall on the computer must let those UDP datagrams in.
- The box publishes the **counts per force** and **counts per torque** of its active
  configuration, with their units, at ``http://192.168.1.1/netftapi2.xml``
  (:mod:`robot_io.netft_scaling`). :meth:`robot_io.netft.NetFTClient.start` reads them there
  (HTTP, once per client; nothing is read when the client is made) and turns every record into
  N and N·m, so a box set to N·mm or to lbf and lbf-in reads right; a unit it does not convert
  is refused with its name. :attr:`NetFTConfig.counts_per_force` / ``counts_per_torque``
  (counts per N and per N·m) set by hand override the box's figures, and then nothing is
  fetched.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .netft_scaling import HTTP_PORT, NetFTScaling
from robot_io.util.config import ConfigBase, check_fields
from robot_io.util.validation import check_number

__all__ = ["MAX_SAMPLE_COUNT", "NETFT_HOST", "RDT_PORT", "NetFTConfig"]

#: The Net F/T's factory address: the default of :attr:`NetFTConfig.host` and of the tools'
#: ``--netft-host``.
NETFT_HOST = "192.168.1.1"
#: The UDP port the Net F/T listens on for RDT requests.
RDT_PORT = 49152
#: The most records one start may ask for: RDT's sample count is a uint32 (0: until stopped).
MAX_SAMPLE_COUNT = 0xFFFFFFFF
#: Added to the covariance diagonal so that it is never singular (N², N²m²).
_COV_FLOOR = 1e-9


@dataclass(frozen=True)
class NetFTConfig(ConfigBase):
    """Where the Net F/T is and how to read it.

    Attributes:
        host: the sensor's address (factory default :data:`NETFT_HOST`, 192.168.1.1) or host name.
        port: its RDT port (49152).
        counts_per_force: counts per N set by hand, or None (default): read the box's counts
            per force unit and its force unit from its ``netftapi2.xml`` when the client starts.
            Give both counts or neither; given, nothing is fetched.
        counts_per_torque: counts per N·m set by hand, or None (read from the box).
        timeout: receive timeout (s): how long :meth:`robot_io.netft.NetFTClient.wait_first` and
            :meth:`~NetFTClient.wait_new` wait by default, and how long a started stream may
            stay silent before each ``timeouts`` tick in :class:`robot_io.netft.NetFTStats`.
        stale_after: an estimate older than this (s, from the record's arrival) reads
            ``stale``; so does every estimate while the stream is stopped.
        sample_count: records the box sends per start (0: stream until stopped).
        force_std: per-axis noise std of Fx, Fy, Fz at rest (N), reported in the covariance.
            The default is a rough figure for a Mini45; measure yours (the std of a few seconds
            of readings at rest).
        torque_std: the same for Tx, Ty, Tz (N·m).
        local_port: the UDP port the client binds (0: any free port).
        http_port: the port of the box's web server (80), where ``netftapi2.xml`` is read.
        http_timeout: the longest wait (s) for that read's connection and for each of its reads.
        restart_after_bias: after :meth:`robot_io.netft.NetFTClient.bias` on a stream started until stopped,
            silence this long (s) means the box stopped streaming on the bias, and the client
            sends start again. Keep it above the box's record interval (1 / its RDT rate).
    """

    host: str = NETFT_HOST
    port: int = RDT_PORT
    counts_per_force: float | None = field(default=None, metadata={"unit": "counts/N"})
    counts_per_torque: float | None = field(default=None, metadata={"unit": "counts/N·m"})
    timeout: float = field(default=1.0, metadata={"unit": "s"})
    stale_after: float = field(default=0.1, metadata={"unit": "s"})
    sample_count: int = 0
    force_std: float = field(default=0.05, metadata={"unit": "N"})
    torque_std: float = field(default=0.002, metadata={"unit": "N·m"})
    local_port: int = 0
    http_port: int = HTTP_PORT
    http_timeout: float = field(default=2.0, metadata={"unit": "s"})
    restart_after_bias: float = field(default=0.1, metadata={"unit": "s"})

    def __post_init__(self) -> None:
        """Check every field; raise ValueError naming the bad one."""
        check_fields(self)
        if not self.host.strip():
            raise ValueError(f"NetFTConfig.host must name the sensor (e.g. '{NETFT_HOST}'), got an empty string")
        if not 1 <= self.port <= 65535:
            raise ValueError(f"NetFTConfig.port must be a UDP port in 1..65535, got {self.port}")
        if not 1 <= self.http_port <= 65535:
            raise ValueError(f"NetFTConfig.http_port must be a TCP port in 1..65535, got {self.http_port}")
        if not 0 <= self.local_port <= 65535:
            raise ValueError(f"NetFTConfig.local_port must be 0 (any) or a UDP port in 1..65535, got {self.local_port}")
        if not 0 <= self.sample_count <= MAX_SAMPLE_COUNT:
            raise ValueError(f"NetFTConfig.sample_count must be in 0..{MAX_SAMPLE_COUNT} (0: until stopped), "
                             f"got {self.sample_count}")
        for name in ("counts_per_force", "counts_per_torque", "timeout", "stale_after", "http_timeout",
                     "restart_after_bias"):
            if getattr(self, name) is not None:
                check_number(f"NetFTConfig.{name}", getattr(self, name), positive=True)
        if (self.counts_per_force is None) != (self.counts_per_torque is None):
            given, missing = (("counts_per_force", "counts_per_torque") if self.counts_per_torque is None
                              else ("counts_per_torque", "counts_per_force"))
            raise ValueError(f"NetFTConfig.{given} is set but {missing} is not: set both (counts per N and per "
                             "N·m) to override the box's figures, or neither to read them from the box")
        for name in ("force_std", "torque_std"):
            check_number(f"NetFTConfig.{name}", getattr(self, name), nonneg=True)

    @property
    def address(self) -> str:
        """``host:port``, for messages."""
        return f"{self.host}:{self.port}"

    def hand_scaling(self) -> NetFTScaling | None:
        """The scaling set by hand (counts per N and per N·m), or None: read from the box."""
        if self.counts_per_force is None or self.counts_per_torque is None:
            return None
        return NetFTScaling(self.counts_per_force, self.counts_per_torque, "N", "N-m", source="config")

    def covariance(self) -> np.ndarray:
        """The 6x6 diagonal covariance of a reading (N², N·m²) from :attr:`force_std` and
        :attr:`torque_std`, floored at 1e-9."""
        std = np.array([self.force_std] * 3 + [self.torque_std] * 3, dtype=np.float64)
        return np.diag(std**2 + _COV_FLOOR)
