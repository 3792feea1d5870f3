"""A client for the ATI Net F/T box: its RDT protocol over UDP, as a wrench source.

The ATI Mini45 on the wrist of the authors' Stretch is read through a Net F/T box, which
streams force/torque records over UDP (ATI's Raw Data Transfer, RDT: :mod:`robot_io.netft_rdt`).
:class:`NetFTClient` speaks it: start and stop streaming, set the software bias, and a
background thread that keeps the newest record. Its :meth:`~NetFTClient.read` has the wrench
source contract of :mod:`robot_io.wrench`, so the sensor can drive a skill (ground truth on the
bench) or feed a recorder exactly as the simulated sensor and the visual estimator do.

Where the box is and how to set the network up: :mod:`robot_io.netft_config`
(:class:`NetFTConfig`); how its counts become N and N·m: :mod:`robot_io.netft_scaling`. This
module also gives the names of those two and of :mod:`robot_io.netft_rdt`, so that one import
serves a user of the sensor.

Bias (zero) the sensor with the gripper at rest, out of contact, wrist level
(``robot/level_robot.py`` in the authors' code): :meth:`NetFTClient.bias` sends RDT's software
bias command; the web page's "bias" button does the same. A box may stop streaming on a bias
command (pynetft, a client of ATI's boxes, re-sends start after each bias for that reason): when
a stream started until stopped goes silent for :attr:`NetFTConfig.restart_after_bias` s after a
bias, the client sends start again (``bias_restarts`` in :class:`NetFTStats`).

Use::

    from robot_io.netft import NetFTClient, NetFTConfig

    with NetFTClient(NetFTConfig(host="192.168.1.1")) as ft:   # opens, starts streaming
        ft.wait_first()                                        # TimeoutError if nothing comes
        ft.bias()
        est = ft.read()              # WrenchEstimate, frame "sensor", N and N·m
        print(est.wrench, est.age, est.stale, est.invalid, ft.stats)

Checks, each counted in :class:`NetFTStats`: a datagram that is not whole records is rejected
(``malformed``); a record whose ``rdt_sequence`` repeats or goes back is dropped
(``out_of_order``), also one with ``rdt_sequence`` 1 arriving mid-stream (late from an earlier
stream: only the stream asked for by the client's own start begins again at 1); missing
``rdt_sequence`` numbers are counted as ``lost``; a record with a non-zero status word is kept
as the newest but its estimate is marked ``invalid`` with the status bits named
(``status_errors``), so a safety monitor stops on it and it is never used as a good reading.
"""

from __future__ import annotations

import socket
import threading
import time
from dataclasses import dataclass, replace
from typing import Callable

from .netft_config import NETFT_HOST, RDT_PORT, NetFTConfig
from .netft_rdt import (
    AUTHORS_SCALING,
    CMD_BIAS,
    CMD_START,
    CMD_STOP,
    RDT_HEADER,
    RECORD_SIZE,
    NetFTPacketError,
    NetFTRecord,
    is_behind,
    make_record,
    parse_packet,
    parse_record,
    request,
    sequence_step,
    status_bits,
    status_reason,
    unpack_records,
)
from .netft_scaling import NetFTError, NetFTScaling, NetFTUnitError, fetch_scaling
from robot_io.util.validation import check_number
from .wrench import WrenchEstimate, estimate_unchecked

__all__ = [
    "AUTHORS_SCALING",
    "CMD_BIAS",
    "CMD_START",
    "CMD_STOP",
    "NETFT_HOST",
    "RDT_HEADER",
    "RDT_PORT",
    "RECORD_SIZE",
    "NetFTClient",
    "NetFTConfig",
    "NetFTError",
    "NetFTPacketError",
    "NetFTRecord",
    "NetFTScaling",
    "NetFTStats",
    "NetFTUnitError",
    "parse_packet",
    "parse_record",
    "request",
    "status_bits",
    "status_reason",
]

#: How often the receive thread looks up from a silent socket (s): the longest wait of close().
_POLL = 0.05


@dataclass
class NetFTStats:
    """Counts since the client was made (a snapshot; :attr:`NetFTClient.stats`).

    Attributes:
        packets: datagrams received.
        records: records accepted (the newest of them is what :meth:`NetFTClient.read` gives).
        malformed: datagrams rejected: not a whole number of 36-byte records.
        out_of_order: records dropped because their ``rdt_sequence`` repeated or went back.
        lost: ``rdt_sequence`` numbers skipped (records the box sent that never arrived).
        ft_gaps: accepted records whose ``ft_sequence`` did not follow the previous record's by
            one. The box numbers its internal samples; when it sends fewer records per second
            than it samples, every record skips some by design, so judge this against the ratio
            of the two rates.
        status_errors: accepted records with a non-zero status word (marked ``invalid``).
        last_status: the status word of the newest accepted record.
        restarts: streams begun (after each start the client sends: its first record, which
            the box numbers 1).
        bias_restarts: starts the client sent again because the stream went silent after a bias.
        timeouts: times a started stream stayed silent for ``timeout`` s.
        socket_errors: receive errors (e.g. "connection refused": nothing listens at the
            address); the last one is :attr:`NetFTClient.last_error`.
    """

    packets: int = 0
    records: int = 0
    malformed: int = 0
    out_of_order: int = 0
    lost: int = 0
    ft_gaps: int = 0
    status_errors: int = 0
    last_status: int = 0
    restarts: int = 0
    bias_restarts: int = 0
    timeouts: int = 0
    socket_errors: int = 0


class NetFTClient:
    """The Net F/T as a wrench source (``read() -> WrenchEstimate | None``).

    :meth:`start` reads the box's counts and units over HTTP (unless the config sets the counts
    by hand; once per client, see :attr:`scaling`), opens a UDP socket to the sensor, starts a
    background thread that receives and checks records, and asks the box to stream; :meth:`stop` asks it to stop (estimates
    read ``stale`` until the next start); :meth:`close` stops, ends the thread and closes the
    socket. As a context manager it starts on entry and closes on exit.

    Estimates: ``t`` is the arrival time of the record on ``clock`` (s; default
    :func:`time.monotonic`, injectable: a simulated robot's ``now`` in tests), ``age =
    clock() - t``, ``stale`` when ``age > stale_after`` or the stream is stopped or the client
    closed, ``seq`` numbers the accepted records 1, 2, 3, ... (over restarts; the box's
    ``rdt_sequence`` restarts at 1 on each start and is in :attr:`latest_record`), frame
    ``"sensor"``, ``wrench`` and ``raw`` the reading (N, N·m), ``covariance`` from the config's
    noise figures, ``invalid`` the status bits when the status word is non-zero.
    """

    def __init__(self, config: NetFTConfig = NetFTConfig(), clock: Callable[[], float] = time.monotonic) -> None:
        """Make the client; nothing is opened or fetched until :meth:`start` (or :meth:`open`)."""
        if not isinstance(config, NetFTConfig):
            raise TypeError(f"config must be a NetFTConfig, got {type(config).__name__}")
        if not callable(clock):
            raise TypeError(f"clock must be a callable returning the time in s, got {clock!r}")
        self._cfg = config
        self._clock = clock
        self._scaling = config.hand_scaling()  # None: read from the box on open()
        self._scale = None if self._scaling is None else self._scaling.scales()
        self._cov = config.covariance()
        self._cov.setflags(write=False)
        self._cond = threading.Condition()
        self._stats = NetFTStats()
        self._sock: socket.socket | None = None
        self._thread: threading.Thread | None = None
        self._closing = threading.Event()
        self._streaming = False
        self._closed = False
        self._latest: tuple[float, NetFTRecord, int] | None = None  # (arrival t, record, seq)
        self._last_rdt: int | None = None
        self._last_ft: int | None = None
        self._expect_new = False  # a start was sent: the stream it asked for begins at rdt_sequence 1
        self._bias_at: float | None = None  # when a bias was sent on a continuous stream (time.monotonic)
        self._last_datagram_at = time.monotonic()
        self._silent_since = time.monotonic()  # when the last datagram arrived (or the stream started)
        #: the last receive error (an OSError), or None
        self.last_error: OSError | None = None

    # ------------------------------------------------------------------ properties
    @property
    def config(self) -> NetFTConfig:
        """The client's configuration (immutable)."""
        return self._cfg

    @property
    def streaming(self) -> bool:
        """True between :meth:`start` and :meth:`stop`."""
        return self._streaming

    @property
    def stats(self) -> NetFTStats:
        """A snapshot of the counters."""
        with self._cond:
            return replace(self._stats)

    @property
    def latest_record(self) -> NetFTRecord | None:
        """The newest accepted record as received (sequence numbers, status, counts), or None."""
        with self._cond:
            return None if self._latest is None else self._latest[1]

    @property
    def scaling(self) -> NetFTScaling | None:
        """How counts become N and N·m: the config's hand-set counts, or the box's figures once
        :meth:`open` has read them (None before)."""
        return self._scaling

    @property
    def local_address(self) -> tuple[str, int] | None:
        """The (address, port) the socket is bound to, or None before :meth:`open`."""
        return None if self._sock is None else self._sock.getsockname()

    # ------------------------------------------------------------------ life cycle
    def open(self) -> None:
        """Open the UDP socket to the sensor and start the receive thread (idempotent).

        First, unless the config sets the counts by hand, reads the box's counts per unit and
        units from ``http://host/netftapi2.xml`` (:func:`robot_io.netft_scaling.fetch_scaling`;
        once per client).

        Raises:
            NetFTError: the client was closed, the box's XML cannot be read (no answer within
                ``http_timeout`` s, an HTTP error, missing fields: the message names the URL), or
                the socket cannot be made or connected (e.g. a host name that does not resolve),
                naming ``host:port``.
            NetFTUnitError: the box reports a force or torque unit this client does not
                convert (the message names it); nothing is streamed.
        """
        if self._closed:
            raise NetFTError(f"the Net F/T client for {self._cfg.address} is closed; make a new one")
        if self._sock is not None:
            return
        cfg = self._cfg
        if self._scaling is None:
            scaling = fetch_scaling(cfg.host, cfg.http_port, cfg.http_timeout)
            self._scaling, self._scale = scaling, scaling.scales()
        try:
            sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        except OSError as exc:
            raise NetFTError(f"cannot make a UDP socket for the Net F/T at {cfg.address}: {exc}") from exc
        try:
            sock.bind(("", cfg.local_port))
            sock.connect((cfg.host, cfg.port))  # and receive only what the sensor sends
            sock.settimeout(min(_POLL, cfg.timeout))
        except OSError as exc:
            sock.close()
            raise NetFTError(f"cannot reach the Net F/T at {cfg.address}: {exc}") from exc
        self._sock = sock
        self._closing.clear()
        self._thread = threading.Thread(target=self._receive_loop, name=f"netft-{cfg.address}", daemon=True)
        self._thread.start()

    def start(self) -> NetFTClient:
        """Open if needed and ask the box to stream (``sample_count`` records, 0: until
        stopped). Returns the client. Does nothing while already streaming (so ``with
        client.start():`` asks once); :meth:`stop` first to restart a stream. Raises NetFTError
        as :meth:`open` does or when the request cannot be sent."""
        if self._streaming:
            return self
        self.open()
        with self._cond:
            self._streaming = True
            self._silent_since = time.monotonic()
        self._request_stream()
        return self

    def _request_stream(self) -> None:
        """Send start; the stream it asks for is numbered from 1 (see :meth:`_on_datagram`)."""
        with self._cond:
            self._expect_new = True
            self._bias_at = None
        self._send(CMD_START, self._cfg.sample_count)

    def stop(self) -> None:
        """Ask the box to stop streaming; estimates read ``stale`` from now on until the next
        :meth:`start`. Does nothing when not streaming."""
        if not self._streaming or self._sock is None:
            return
        with self._cond:
            self._streaming = False
            self._bias_at = None
        try:
            self._send(CMD_STOP, 0)
        except NetFTError:
            pass  # the box may be gone; a stopped client is what the caller wants either way

    def bias(self) -> None:
        """Send the software bias command: the box subtracts its present reading from every
        record that follows. Do it at rest, out of contact; records already on the way still
        carry the old offset (wait for new ones with :meth:`wait_new`).

        On a stream started until stopped (``sample_count`` 0), the receive thread then watches
        it: silent for ``restart_after_bias`` s after the bias (the box stopped streaming on it),
        the client sends start again, once (``bias_restarts``); records that still arrive later
        than ``restart_after_bias`` s after the bias end the watch.

        Raises:
            NetFTError: the client is not open, or the request cannot be sent.
        """
        self._send(CMD_BIAS, 0)
        with self._cond:
            if self._streaming and self._cfg.sample_count == 0:
                self._bias_at = time.monotonic()

    def close(self) -> None:
        """Stop streaming, end the receive thread and close the socket (idempotent)."""
        if self._closed:
            return
        self.stop()
        self._closed = True
        self._closing.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
            self._thread = None
        if self._sock is not None:
            self._sock.close()
            self._sock = None
        with self._cond:
            self._cond.notify_all()

    def __enter__(self) -> NetFTClient:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        s = self._stats
        return (f"NetFTClient({self._cfg.address}, streaming={self._streaming}, records={s.records}, "
                f"malformed={s.malformed}, out_of_order={s.out_of_order}, lost={s.lost}, "
                f"status_errors={s.status_errors})")

    # ------------------------------------------------------------------ reading
    def read(self) -> WrenchEstimate | None:
        """The newest estimate with its age (s) now, or None before the first record.

        ``stale`` when older than ``stale_after``, or the stream is stopped or the client
        closed; ``invalid`` names the status bits of a record with a non-zero status word.
        Reading twice without a new record gives the same ``t`` and ``seq``, a larger ``age``.
        """
        with self._cond:
            latest = self._latest
            live = self._streaming and not self._closed
        if latest is None:
            return None
        t, rec, seq = latest
        age = float(self._clock()) - t
        return estimate_unchecked(
            t=t,
            wrench=rec.wrench.copy(),
            covariance=self._cov.copy(),
            frame="sensor",
            seq=seq,
            age=age,
            stale=not live or age > self._cfg.stale_after,
            raw=rec.wrench.copy(),
            invalid=status_reason(rec.status),
            arrived=t,  # stamped on arrival: the box's own delay is under a millisecond
        )

    def wait_new(self, after_seq: int = 0, timeout: float | None = None) -> WrenchEstimate:
        """Wait (real time) for an estimate with ``seq > after_seq`` and return it.

        Args:
            after_seq: the ``seq`` of the last estimate seen (0: any).
            timeout: longest wait (s); default the config's ``timeout``.

        Raises:
            TimeoutError: none arrived in time; the message names ``host:port`` and the counters.
            NetFTError: the client is closed or was never started.
        """
        limit = self._cfg.timeout if timeout is None else check_number("timeout", timeout, positive=True)
        if self._sock is None:
            raise NetFTError(f"the Net F/T client for {self._cfg.address} is not open; call start() first")
        deadline = time.monotonic() + limit
        with self._cond:
            while self._latest is None or self._latest[2] <= after_seq:
                left = deadline - time.monotonic()
                if self._closed:
                    raise NetFTError(f"the Net F/T client for {self._cfg.address} was closed while waiting")
                if left <= 0:
                    break
                self._cond.wait(left)
            got = self._latest is not None and self._latest[2] > after_seq
        if not got:
            s = self.stats
            what = "no record" if s.records == 0 else f"no new record after seq {after_seq}"
            hint = (f"; last receive error: {self.last_error}" if self.last_error is not None else
                    " (is the sensor powered and on this subnet, is streaming started?)")
            raise TimeoutError(f"{what} from the Net F/T at {self._cfg.address} within {limit:g} s "
                               f"(received {s.packets} datagrams, {s.malformed} malformed, "
                               f"{s.out_of_order} out of order){hint}")
        est = self.read()
        assert est is not None
        return est

    def wait_first(self, timeout: float | None = None) -> WrenchEstimate:
        """Wait (real time) for the first record and return its estimate; TimeoutError naming
        ``host:port`` when none arrives within ``timeout`` s (default the config's)."""
        return self.wait_new(0, timeout)

    # ------------------------------------------------------------------ internals
    def _send(self, command: int, count: int) -> None:
        sock = self._sock
        if sock is None:
            raise NetFTError(f"the Net F/T client for {self._cfg.address} is not open; call start() first")
        try:
            sock.send(request(command, count))
        except OSError as exc:
            raise NetFTError(f"cannot send RDT command 0x{command:04x} to the Net F/T at {self._cfg.address}: {exc}") from exc

    def _receive_loop(self) -> None:
        sock = self._sock
        assert sock is not None
        buf = bytearray(RECORD_SIZE * 64 + 1)  # one more byte than any whole-record datagram we accept
        view = memoryview(buf)
        while not self._closing.is_set():
            try:
                n = sock.recv_into(buf)
            except socket.timeout:  # TimeoutError since Python 3.10
                self._on_silence()
                continue
            except OSError as exc:  # e.g. ECONNREFUSED: an ICMP "port unreachable" came back
                if self._closing.is_set():
                    return
                with self._cond:
                    self._stats.socket_errors += 1
                    self.last_error = exc
                self._closing.wait(_POLL)
                continue
            self._on_datagram(bytes(view[:n]))

    def _on_silence(self) -> None:
        restart = False
        with self._cond:
            now = time.monotonic()
            if self._streaming and now - self._silent_since >= self._cfg.timeout:
                self._stats.timeouts += 1
                self._silent_since = now
            if (self._bias_at is not None and self._streaming
                    and now - max(self._bias_at, self._last_datagram_at) >= self._cfg.restart_after_bias):
                self._bias_at = None
                self._stats.bias_restarts += 1
                restart = True
        if restart:
            try:
                self._request_stream()
            except NetFTError as exc:  # counted; the silence goes on and ages the estimates (stale)
                with self._cond:
                    self._stats.socket_errors += 1
                    self.last_error = exc.__cause__ if isinstance(exc.__cause__, OSError) else OSError(str(exc))

    def _on_datagram(self, data: bytes) -> None:
        """Check one datagram's records and keep the newest good one (receive thread)."""
        now = float(self._clock())
        n, rest = divmod(len(data), RECORD_SIZE)
        with self._cond:
            st = self._stats
            st.packets += 1
            mono = time.monotonic()
            self._silent_since = self._last_datagram_at = mono
            if self._bias_at is not None and mono - self._bias_at > self._cfg.restart_after_bias:
                self._bias_at = None  # the stream went on after the bias
            if n == 0 or rest:
                st.malformed += 1
                return
            newest = None
            for f in unpack_records(data):
                rdt, ft, status = f[0], f[1], f[2]
                first_seen = self._last_rdt is None
                d = 1 if first_seen else sequence_step(self._last_rdt, rdt)  # type: ignore[arg-type]
                behind = is_behind(d)
                if self._expect_new and (rdt == 1 or behind):
                    # the stream our start asked for: the box numbers it from 1 (a smaller number
                    # than the last one seen: its first records were lost)
                    st.restarts += 1
                    st.lost += rdt - 1 if rdt >= 1 else 0
                    self._expect_new = False
                elif behind:  # a repeat, an older record, or a late rdt 1 of an earlier stream
                    st.out_of_order += 1
                    continue
                else:
                    st.lost += d - 1
                    if first_seen:
                        self._expect_new = False  # nothing before it: it is this stream's
                if self._last_ft is not None and sequence_step(self._last_ft, ft) != 1:
                    st.ft_gaps += 1
                self._last_rdt, self._last_ft = rdt, ft
                st.records += 1
                st.last_status = status
                if status:
                    st.status_errors += 1
                newest = f
            if newest is not None:
                self._latest = (now, make_record(newest, self._scale), st.records)
                self._cond.notify_all()
