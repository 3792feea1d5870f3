"""ATI's Raw Data Transfer (RDT) protocol of the Net F/T: requests, records, status words.

Pure functions, no sockets: :class:`robot_io.netft.NetFTClient` sends what :func:`request`
makes and checks what :func:`unpack_records` reads; :func:`parse_record` / :func:`parse_packet`
are the same parsing for tools and tests.

Protocol (big-endian). Request, 8 bytes: ``uint16 0x1234`` (header), ``uint16 command``,
``uint32 sample count`` (0: stream until stopped). Commands: ``0x0000`` stop streaming,
``0x0002`` start high-speed real-time streaming, ``0x0042`` set the software bias. Record,
36 bytes: ``uint32 rdt_sequence`` (1 for the first record after a start, +1 per record sent),
``uint32 ft_sequence`` (the box's internal sample number), ``uint32 status`` (0 when healthy;
any set bit is an error the box reports), then ``int32 Fx, Fy, Fz, Tx, Ty, Tz`` in counts. A
datagram may hold several records back to back (the box's buffered mode); anything that is not
a whole number of records is rejected.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, field
from typing import Iterator

import numpy as np

from .netft_config import MAX_SAMPLE_COUNT, NetFTConfig
from .netft_scaling import NetFTScaling

__all__ = [
    "AUTHORS_SCALING",
    "CMD_BIAS",
    "CMD_START",
    "CMD_STOP",
    "RDT_HEADER",
    "RECORD_SIZE",
    "NetFTPacketError",
    "NetFTRecord",
    "is_behind",
    "make_record",
    "parse_packet",
    "parse_record",
    "request",
    "sequence_step",
    "status_bits",
    "status_reason",
    "unpack_records",
]

#: The first field of every RDT request.
RDT_HEADER = 0x1234
#: RDT commands.
CMD_STOP = 0x0000
CMD_START = 0x0002
CMD_BIAS = 0x0042
#: Bytes in one RDT record (three uint32 and six int32, big-endian).
RECORD_SIZE = 36

_REQUEST = struct.Struct(">HHI")
_RECORD = struct.Struct(">III6i")
#: Sequence numbers are uint32: they wrap around past this.
_U32 = 0xFFFFFFFF
_HALF = 1 << 31

#: The authors' assumption (1,000,000 counts per N and per N·m): the default of the pure parsers
#: :func:`parse_record` / :func:`parse_packet`; a client reads its box's own figures instead.
AUTHORS_SCALING = NetFTScaling(1_000_000.0, 1_000_000.0, "N", "N-m", source="config")

#: One record's fields as unpacked: rdt_sequence, ft_sequence, status, then the six counts.
RecordFields = tuple[int, ...]


class NetFTPacketError(ValueError):
    """A datagram that is not a whole number of 36-byte RDT records."""


@dataclass(frozen=True)
class NetFTRecord:
    """One RDT record.

    Attributes:
        rdt_sequence: the record's number in its stream (1 after a start).
        ft_sequence: the box's internal sample number.
        status: the status word (0: healthy).
        counts: ``(Fx, Fy, Fz, Tx, Ty, Tz)`` as sent (counts).
        wrench: the same in N and N·m (counts / counts per unit), float64 (6,).
    """

    rdt_sequence: int
    ft_sequence: int
    status: int
    counts: tuple[int, int, int, int, int, int]
    wrench: np.ndarray = field(compare=False)

    @property
    def ok(self) -> bool:
        """True when the status word is 0."""
        return self.status == 0


def request(command: int, sample_count: int = 0) -> bytes:
    """The 8-byte RDT request for ``command`` (e.g. :data:`CMD_START`) and ``sample_count``
    records (0: until stopped); raises ValueError for values that do not fit their fields."""
    if not 0 <= command <= 0xFFFF:
        raise ValueError(f"RDT command must fit a uint16, got {command!r}")
    if not 0 <= sample_count <= MAX_SAMPLE_COUNT:
        raise ValueError(f"RDT sample count must fit a uint32, got {sample_count!r}")
    return _REQUEST.pack(RDT_HEADER, command, sample_count)


def _scales(scaling: NetFTScaling | NetFTConfig) -> np.ndarray:
    if isinstance(scaling, NetFTConfig):
        hand = scaling.hand_scaling()
        if hand is None:
            raise ValueError("this NetFTConfig has no counts per N and per N·m (a client reads them from the box "
                             "when it starts); pass a NetFTScaling, or a NetFTConfig with both counts set")
        scaling = hand
    if not isinstance(scaling, NetFTScaling):
        raise TypeError(f"scaling must be a NetFTScaling or a NetFTConfig, got {type(scaling).__name__}")
    return scaling.scales()


def make_record(fields_: RecordFields, scale: np.ndarray) -> NetFTRecord:
    """The record of unpacked ``fields_`` (see :func:`unpack_records`), its counts times
    ``scale`` (:meth:`NetFTScaling.scales`: N and N·m per count)."""
    counts = fields_[3:]
    wrench = np.array(counts, dtype=np.float64) * scale
    return NetFTRecord(fields_[0], fields_[1], fields_[2], counts, wrench)  # type: ignore[arg-type]


def unpack_records(data: bytes) -> Iterator[RecordFields]:
    """The fields of each record in ``data``, a whole number of :data:`RECORD_SIZE`-byte records
    (the caller checks the length), unscaled and unchecked: the receive loop's fast path."""
    return _RECORD.iter_unpack(data)


def sequence_step(last: int, new: int) -> int:
    """How far ``new`` is past ``last`` as uint32 sequence numbers (wrapping): 1 for the next."""
    return (new - last) & _U32


def is_behind(step: int) -> bool:
    """Whether a :func:`sequence_step` means a repeat (0) or an older number (half the range
    or more back)."""
    return step == 0 or step >= _HALF


def parse_record(data: bytes, scaling: NetFTScaling | NetFTConfig = AUTHORS_SCALING) -> NetFTRecord:
    """One 36-byte RDT record, its forces and torques turned into N and N·m with ``scaling``
    (a :class:`NetFTScaling`, e.g. the box's, or a :class:`NetFTConfig` with both counts set by
    hand; default the authors' 1,000,000 counts per N and per N·m).

    Raises:
        NetFTPacketError: ``data`` is not exactly :data:`RECORD_SIZE` bytes (its length named).
        ValueError: a NetFTConfig without counts.
    """
    if len(data) != RECORD_SIZE:
        raise NetFTPacketError(f"an RDT record is {RECORD_SIZE} bytes, got {len(data)}")
    return make_record(_RECORD.unpack(data), _scales(scaling))


def parse_packet(data: bytes, scaling: NetFTScaling | NetFTConfig = AUTHORS_SCALING) -> list[NetFTRecord]:
    """The records of one datagram, in the order sent (one in real-time streaming, several
    in the box's buffered mode), scaled as :func:`parse_record` does.

    Raises:
        NetFTPacketError: the datagram is empty or not a whole number of 36-byte records.
        ValueError: a NetFTConfig without counts.
    """
    n, rest = divmod(len(data), RECORD_SIZE)
    if n == 0 or rest:
        raise NetFTPacketError(f"an RDT datagram holds whole {RECORD_SIZE}-byte records, got {len(data)} bytes")
    scale = _scales(scaling)
    return [make_record(f, scale) for f in _RECORD.iter_unpack(data)]


def status_bits(status: int) -> tuple[int, ...]:
    """The numbers (0 = least significant) of the bits set in a status word."""
    return tuple(i for i in range(32) if status >> i & 1)


def status_reason(status: int) -> str | None:
    """None for a healthy status word (0); else the ``invalid`` reason an estimate carries,
    naming the word and its set bits, e.g. ``"netft_status 0x80000002 (bits 1, 31)"``."""
    if status == 0:
        return None
    return f"netft_status 0x{status:08x} (bits {', '.join(map(str, status_bits(status)))})"
