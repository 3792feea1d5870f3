"""A fake ATI Net F/T box on 127.0.0.1 for the tests and the benchmark.

It answers RDT requests on an ephemeral UDP port like the device: ``0x0002`` starts streaming
records to the sender (``sample count`` records, 0: until stopped), numbered from
``rdt_sequence`` 1 on each start; ``0x0000`` stops; ``0x0042`` biases (subtracts the present
reading from every later record; with ``stop_on_bias`` it also stops streaming, as pynetft's
fake box models the device). ``ft_sequence`` counts the records it has ever made.

Its web server (``http_port``, 127.0.0.1) serves ``/netftapi2.xml`` with ``cfgcpf``, ``cfgcpt``,
``scfgfu`` and ``scfgtu`` (the counts per force and torque unit and the units it streams in; a
unit it does not know streams as if it were N or N·m). ``http_mode``: ``"ok"``, ``"404"``
(not found) or ``"silent"`` (accepts the connection and never answers, until closed);
``http_requests`` lists the paths asked for.

Timing: ``rate_hz`` records per second on a thread, ``math.inf`` as fast as it can, or None
for none on its own: then the test sends each record with :meth:`FakeNetFT.push` (lockstep
with a simulated clock, no timing involved).

Faults, for the next records (:meth:`FakeNetFT.inject`): ``"short"`` (a 20-byte datagram),
``"long"`` (40 bytes), ``"status"`` (the status word ``status``), ``"repeat"`` (the previous
``rdt_sequence`` again), ``"backwards"`` (``rdt_sequence`` 5 back), ``"skip"`` (one
``rdt_sequence`` left out, as a lost datagram), ``"silent"`` (nothing sent, time passes),
``"first"`` (``rdt_sequence`` 1, as a late record of an earlier stream; the stream goes on).
"""

from __future__ import annotations

import math
import select
import socket
import struct
import threading
import time
from collections import deque
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

import numpy as np

HEADER = 0x1234
_REQ = struct.Struct(">HHI")
_REC = struct.Struct(">III6i")
FAULTS = ("short", "long", "status", "repeat", "backwards", "skip", "silent", "first")
#: N, and N·m, in one of the box's units (written here apart from the client's own table)
_LBF_N = 4.4482216152605
UNIT_SIZE = {"N": 1.0, "lbf": _LBF_N, "kN": 1000.0, "N-m": 1.0, "Nm": 1.0, "N-mm": 0.001, "Nmm": 0.001,
             "lbf-in": _LBF_N * 0.0254, "lbf-ft": _LBF_N * 0.3048}
HTTP_MODES = ("ok", "404", "silent")


class FakeNetFT:
    """A fake Net F/T on ``127.0.0.1``; use as a context manager (starts and stops its thread).

    Args:
        wrench: what the sensor feels (N, N·m, sensor frame): a 6-vector, or a callable
            returning one each time a record is made.
        rate_hz: records per second while streaming (``math.inf``: as fast as it can; None:
            only :meth:`push`).
        counts_per_force / counts_per_torque: the box's scaling (counts per force unit and per
            torque unit), as its netftapi2.xml says.
        noise_std: (force N, torque N·m) std of seeded Gaussian noise added to every record.
        seed: seed of that noise.
        force_unit / torque_unit: the units it streams in (``scfgfu``, ``scfgtu``).
        stop_on_bias: stop streaming on a bias command.
        http_mode: how its web server answers (see the module docstring).
    """

    def __init__(
        self,
        wrench: object = (0.0,) * 6,
        rate_hz: float | None = 1000.0,
        counts_per_force: float = 1e6,
        counts_per_torque: float = 1e6,
        noise_std: tuple[float, float] = (0.0, 0.0),
        seed: int = 0,
        force_unit: str = "N",
        torque_unit: str = "N-m",
        stop_on_bias: bool = False,
        http_mode: str = "ok",
    ) -> None:
        if http_mode not in HTTP_MODES:
            raise ValueError(f"unknown http_mode {http_mode!r}; known: {HTTP_MODES}")
        self._wrench = wrench
        self.rate_hz = rate_hz
        self.counts_per_force, self.counts_per_torque = counts_per_force, counts_per_torque
        self.force_unit, self.torque_unit = force_unit, torque_unit
        self.stop_on_bias, self.http_mode = stop_on_bias, http_mode
        # counts per N and per N·m of what it streams
        self._scale = np.array([counts_per_force / UNIT_SIZE.get(force_unit, 1.0)] * 3
                               + [counts_per_torque / UNIT_SIZE.get(torque_unit, 1.0)] * 3, dtype=np.float64)
        self._noise = np.repeat(np.asarray(noise_std, dtype=np.float64), 3)
        self._rng = np.random.default_rng(seed)
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._sock.bind(("127.0.0.1", 0))
        self._lock = threading.RLock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._client: tuple[str, int] | None = None
        self._remaining = 0  # records left in this stream; -1: until stopped
        self._rdt = 0
        self._ft = 0
        self._bias = np.zeros(6, dtype=np.int64)
        self._faults: deque[str] = deque()
        self.status = 0x80000001  # the status word a "status" fault sends
        #: every request received: (command, sample count)
        self.commands: list[tuple[int, int]] = []
        #: datagrams sent
        self.sent = 0
        self.streaming = threading.Event()
        self.stopped = threading.Event()
        self._commanded = threading.Condition(self._lock)
        #: the paths its web server was asked for
        self.http_requests: list[str] = []
        self._http = ThreadingHTTPServer(("127.0.0.1", 0), self._handler())
        self._http_thread: threading.Thread | None = None

    # ------------------------------------------------------------------ life cycle
    @property
    def port(self) -> int:
        """The UDP port it answers on."""
        return self._sock.getsockname()[1]

    @property
    def http_port(self) -> int:
        """The TCP port its web server answers on."""
        return self._http.server_address[1]

    def netftapi2_xml(self) -> str:
        """What it serves at /netftapi2.xml (the fields a client reads, and a few others)."""
        return ("<?xml version=\"1.0\" encoding=\"utf-8\"?>\n<netft>\n<prodname>Fake Net F/T</prodname>\n"
                f"<cfgcpf>{self.counts_per_force:g}</cfgcpf>\n<cfgcpt>{self.counts_per_torque:g}</cfgcpt>\n"
                f"<scfgfu>{self.force_unit}</scfgfu>\n<scfgtu>{self.torque_unit}</scfgtu>\n"
                "<comrdte>Enabled</comrdte>\n<runstat>0x00000000</runstat>\n</netft>\n")

    def start(self) -> FakeNetFT:
        self._thread = threading.Thread(target=self._loop, name="fake-netft", daemon=True)
        self._thread.start()
        self._http_thread = threading.Thread(target=self._http.serve_forever, kwargs={"poll_interval": 0.05},
                                             name="fake-netft-http", daemon=True)
        self._http_thread.start()
        return self

    def close(self) -> None:
        self._stop.set()  # also ends a "silent" answer
        if self._thread is not None:
            self._thread.join(timeout=5.0)
            self._thread = None
        if self._http_thread is not None:
            self._http.shutdown()
            self._http_thread.join(timeout=5.0)
            self._http_thread = None
        self._http.server_close()
        self._sock.close()

    def _handler(self) -> type[BaseHTTPRequestHandler]:
        box = self

        class Handler(BaseHTTPRequestHandler):
            def do_GET(self) -> None:  # noqa: N802 (the http.server name)
                box.http_requests.append(self.path)
                if box.http_mode == "silent":
                    box._stop.wait(5.0)  # bounded: close() sets it
                    self.close_connection = True
                    return
                if box.http_mode == "404" or self.path.split("?")[0] != "/netftapi2.xml":
                    self.send_error(404, "Not Found")
                    return
                body = box.netftapi2_xml().encode()
                self.send_response(200)
                self.send_header("Content-Type", "text/xml")
                self.send_header("Content-Length", str(len(body)))
                self.end_headers()
                self.wfile.write(body)

            def log_message(self, format: str, *args: object) -> None:  # noqa: A002 (the base's name)
                pass

        return Handler

    def __enter__(self) -> FakeNetFT:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()

    @property
    def thread_alive(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    # ------------------------------------------------------------------ test controls
    def set_wrench(self, wrench: object) -> None:
        """What the sensor feels from now on (a 6-vector or a callable)."""
        with self._lock:
            self._wrench = wrench

    def inject(self, fault: str, n: int = 1) -> None:
        """Apply ``fault`` to the next ``n`` records (see the module docstring)."""
        if fault not in FAULTS:
            raise ValueError(f"unknown fault {fault!r}; known: {FAULTS}")
        with self._lock:
            self._faults.extend([fault] * n)

    def wait_command(self, count: int, timeout: float = 5.0) -> None:
        """Wait until at least ``count`` requests have been received."""
        deadline = time.monotonic() + timeout
        with self._commanded:
            while len(self.commands) < count:
                left = deadline - time.monotonic()
                if left <= 0:
                    raise TimeoutError(f"fake Net F/T: {len(self.commands)} requests, waited for {count}")
                self._commanded.wait(left)

    def push(self, n: int = 1) -> None:
        """Send ``n`` records now to the streaming client (none if it is not streaming)."""
        with self._lock:
            for _ in range(n):
                self._send_one()

    # ------------------------------------------------------------------ device side
    def _reading(self) -> np.ndarray:
        w = self._wrench() if callable(self._wrench) else self._wrench  # type: ignore[operator]
        w = np.asarray(w, dtype=np.float64)
        if self._noise.any():
            w = w + self._noise * self._rng.standard_normal(6)
        return np.round(w * self._scale).astype(np.int64)

    def _handle(self, data: bytes, addr: tuple[str, int]) -> None:
        if len(data) != _REQ.size:
            return  # the box ignores what is not a request
        header, command, count = _REQ.unpack(data)
        if header != HEADER:
            return
        with self._lock:
            self.commands.append((command, count))
            if command == 0x0002:
                self._client, self._rdt = addr, 0
                self._remaining = count if count else -1
                self.stopped.clear()
                self.streaming.set()
            elif command == 0x0000:
                self._remaining = 0
                self.streaming.clear()
                self.stopped.set()
            elif command == 0x0042:
                self._bias = self._bias + self._reading()
                if self.stop_on_bias:
                    self._remaining = 0
                    self.streaming.clear()
            self._commanded.notify_all()

    def _send_one(self) -> None:
        if self._client is None or self._remaining == 0:
            return
        fault = self._faults.popleft() if self._faults else None
        self._ft += 1
        if fault == "silent":
            return
        if fault == "skip":
            self._rdt += 1
        self._rdt += 1
        rdt = {"repeat": self._rdt - 1, "backwards": self._rdt - 5, "first": 1}.get(fault or "", self._rdt)  # type: ignore[arg-type]
        if fault in ("repeat", "backwards", "first"):
            self._rdt -= 1  # the stream goes on where it was
        counts = self._reading() - self._bias
        counts = np.clip(counts, -(2**31), 2**31 - 1)
        data = _REC.pack(max(rdt, 0) & 0xFFFFFFFF, self._ft & 0xFFFFFFFF, self.status if fault == "status" else 0,
                         *(int(c) for c in counts))
        if fault == "short":
            data = data[:20]
        elif fault == "long":
            data = data + b"\0\0\0\0"
        try:
            self._sock.sendto(data, self._client)
        except OSError:
            return
        self.sent += 1
        if self._remaining > 0:
            self._remaining -= 1
            if self._remaining == 0:
                self.streaming.clear()

    def _loop(self) -> None:
        sock = self._sock
        next_due = time.monotonic()
        while not self._stop.is_set():
            with self._lock:
                active = self._client is not None and self._remaining != 0 and self.rate_hz is not None
                rate = self.rate_hz
            if active and rate is not None and math.isinf(rate):
                wait = 0.0
            elif active and rate is not None:
                wait = max(0.0, next_due - time.monotonic())
            else:
                wait = 0.02
            ready, _, _ = select.select([sock], [], [], wait)
            if ready:
                try:
                    data, addr = sock.recvfrom(64)
                except OSError:
                    continue
                self._handle(data, addr)
                next_due = time.monotonic()
                continue
            if not active:
                continue
            with self._lock:
                if rate is not None and math.isinf(rate):
                    for _ in range(32):
                        self._send_one()
                else:
                    self._send_one()
                    next_due += 1.0 / rate  # type: ignore[operator]
                    if next_due < time.monotonic() - 0.05:  # fell far behind: do not burst
                        next_due = time.monotonic()

