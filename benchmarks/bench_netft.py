"""How fast the Net F/T client parses and receives RDT records.

Run from the repository root::

    python benchmarks/bench_netft.py [--seconds 2]

Prints the CPU, then:

- ``parse_record``: records parsed per second by :func:`robot_io.netft.parse_record` in a pure
  loop over one 36-byte record (no sockets);
- ``parse_packet``: records per second from 40-record datagrams (the box's buffered mode);
- ``loopback``: records the :class:`~robot_io.netft.NetFTClient` accepted per second from the
  fake Net F/T of ``tests/fake_netft.py`` on 127.0.0.1 streaming as fast as it can (one record
  per datagram, both ends in this Python process), with the datagrams the fake sent and the
  client's counters (``lost``: records sent but never received, e.g. a full receive buffer).
  The client reads the fake's counts and units from its ``netftapi2.xml`` first, as on a real
  box; the time that took is printed too.

A real Net F/T streams at most about 7,000 records per second; the loopback figure says
whether the client keeps up with that on this machine.
"""

from __future__ import annotations

import math
import struct
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from _common import cpu_model  # noqa: E402
from fake_netft import FakeNetFT  # noqa: E402

from robot_io.netft import AUTHORS_SCALING, NetFTClient, NetFTConfig, parse_packet, parse_record  # noqa: E402
from robot_io.util.cli import OneLineParser, positive_float, run_script  # noqa: E402


def rate_of(fn, records_per_call: int, seconds: float) -> float:
    """Calls ``fn`` for about ``seconds`` s; returns records per second."""
    n = 0
    t0 = time.perf_counter()
    deadline = t0 + seconds
    while True:
        for _ in range(1000):
            fn()
        n += 1000
        now = time.perf_counter()
        if now >= deadline:
            return n * records_per_call / (now - t0)


def main(argv: list[str] | None = None) -> None:
    parser = OneLineParser(prog="bench_netft", description=__doc__.split("\n", 1)[0])
    parser.add_argument("--seconds", type=positive_float, default=2.0, help="duration of each measurement (s)")
    args = parser.parse_args(argv)
    seconds = args.seconds

    print(f"CPU: {cpu_model()}")
    cfg = AUTHORS_SCALING  # 1,000,000 counts per N and per N·m
    one = struct.pack(">III6i", 1, 1, 0, 1_500_000, -2_250_000, 10_000_000, 125_000, -500_000, 30_000)
    print(f"parse_record: {rate_of(lambda: parse_record(one, cfg), 1, seconds):,.0f} records/s")
    forty = one * 40
    print(f"parse_packet: {rate_of(lambda: parse_packet(forty, cfg), 40, seconds):,.0f} records/s (40 per datagram)")

    with FakeNetFT(wrench=(1.5, -2.25, 10.0, 0.125, -0.5, 0.03), rate_hz=math.inf) as srv:
        ft = NetFTClient(NetFTConfig(host="127.0.0.1", port=srv.port, http_port=srv.http_port))
        t_open = time.perf_counter()
        with ft:
            http_ms = 1000.0 * (time.perf_counter() - t_open)
            ft.wait_first(5.0)
            s0, sent0, t0 = ft.stats, srv.sent, time.perf_counter()
            time.sleep(seconds)
            s1, sent1, t1 = ft.stats, srv.sent, time.perf_counter()
    dt = t1 - t0
    got = s1.records - s0.records
    print(f"loopback: {got / dt:,.0f} records/s accepted (fake sent {(sent1 - sent0) / dt:,.0f}/s; "
          f"lost {s1.lost - s0.lost}, malformed {s1.malformed}, out of order {s1.out_of_order}, "
          f"over {dt:.2f} s)")
    print(f"netftapi2.xml read and stream started in {http_ms:.1f} ms ({ft.scaling.describe()})")


if __name__ == "__main__":
    raise SystemExit(run_script("bench_netft", main))
