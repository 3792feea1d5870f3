"""The ATI Net F/T client: the RDT protocol without sockets, then the client against a fake
Net F/T on 127.0.0.1 (tests/fake_netft.py), then the client as the wrench source of a guarded
move on the simulated Stretch.

Waits are on events with generous limits (the client's ``wait_new``, the fake's
``wait_command``), never a sleep that hopes; the guarded move runs in lockstep with the
simulated clock (one record pushed per driver sleep), so it is the same on every run.
"""

from __future__ import annotations

import struct
import threading
import time

import numpy as np
import pytest
from fake_netft import FakeNetFT

from controllers.guarded import GuardedMoveConfig, StopCondition, guarded_move
from controllers.safety import SafetyMonitor
from robot_io import ForwardingDriver, WrenchSource
from robot_io.sim import MockStretch, SimSensorConfig
from robot_io.netft import (
    CMD_BIAS,
    CMD_START,
    CMD_STOP,
    RECORD_SIZE,
    NetFTClient,
    NetFTConfig,
    NetFTError,
    NetFTPacketError,
    NetFTScaling,
    NetFTUnitError,
    parse_packet,
    parse_record,
    request,
    status_bits,
    status_reason,
)
from robot_io.netft_scaling import FORCE_UNITS, TORQUE_UNITS, parse_netftapi2
from robot_io.util.config import ConfigError

WAIT = 5.0  # s: the longest any event wait here may take (they take milliseconds)
W = np.array([1.5, -2.25, 10.0, 0.125, -0.5, 0.03])


def record_bytes(rdt: int, ft: int, status: int, counts) -> bytes:
    return struct.pack(">III6i", rdt, ft, status, *counts)


class FakeClock:
    """A clock a test sets by hand (s)."""

    def __init__(self, t: float = 100.0) -> None:
        self.t = t

    def __call__(self) -> float:
        return self.t


def netft_threads() -> list[threading.Thread]:
    return [t for t in threading.enumerate() if t.name.startswith("netft-")]


@pytest.fixture
def server():
    """A fake Net F/T that sends a record only when the test pushes one."""
    with FakeNetFT(wrench=W, rate_hz=None) as srv:
        yield srv


def client_for(srv: FakeNetFT, clock=time.monotonic, **kw) -> NetFTClient:
    """A client of the fake box, which reads the box's counts and units from its web server."""
    return NetFTClient(NetFTConfig(host="127.0.0.1", port=srv.port, http_port=srv.http_port, **kw), clock=clock)


def push_and_wait(srv: FakeNetFT, client: NetFTClient, n: int = 1, datagrams: int | None = None):
    """Push ``n`` records and wait until the client has received ``datagrams`` (default ``n``)
    more datagrams; return the newest estimate."""
    before = client.stats.packets
    srv.push(n)
    want = before + (n if datagrams is None else datagrams)
    seq = 0
    deadline = time.monotonic() + WAIT
    while client.stats.packets < want:
        assert time.monotonic() < deadline, f"the client received {client.stats.packets - before} of {want - before}"
        try:
            seq = client.wait_new(seq, timeout=0.05).seq
        except TimeoutError:
            pass
    return client.read()


def started(srv: FakeNetFT, client: NetFTClient) -> NetFTClient:
    client.start()
    srv.wait_command(1, WAIT)
    return client


# ------------------------------------------------------------------------- 1. the protocol
def test_requests_are_the_8_byte_big_endian_rdt_commands() -> None:
    assert request(CMD_START) == bytes.fromhex("1234000200000000")
    assert request(CMD_STOP) == bytes.fromhex("1234000000000000")
    assert request(CMD_BIAS) == bytes.fromhex("1234004200000000")
    assert request(CMD_START, 1) == bytes.fromhex("1234000200000001")  # what the authors' netft sent
    with pytest.raises(ValueError, match="uint16"):
        request(0x10000)
    with pytest.raises(ValueError, match="uint32"):
        request(CMD_START, -1)


def test_a_record_is_parsed_and_scaled_with_the_default_counts() -> None:
    rec = parse_record(record_bytes(7, 123456, 0, [1_500_000, -2_250_000, 10_000_000, 125_000, -500_000, 30_000]))
    assert (rec.rdt_sequence, rec.ft_sequence, rec.status, rec.ok) == (7, 123456, 0, True)
    assert rec.counts == (1_500_000, -2_250_000, 10_000_000, 125_000, -500_000, 30_000)
    np.testing.assert_allclose(rec.wrench, W, rtol=0, atol=1e-12)


def test_torques_use_the_counts_per_torque_and_forces_the_counts_per_force() -> None:
    """The authors' parser divided Tx by the force constant; here Tx, Ty, Tz all use the torque one."""
    cfg = NetFTConfig(counts_per_force=1000.0, counts_per_torque=250.0)
    rec = parse_record(record_bytes(1, 1, 0, [1000, 2000, -3000, 250, 500, -750]), cfg)
    np.testing.assert_allclose(rec.wrench, [1, 2, -3, 1, 2, -3])


def test_datagrams_that_are_not_whole_records_are_refused_with_their_length() -> None:
    good = record_bytes(1, 1, 0, [0] * 6)
    for bad in (b"", good[:20], good[:35], good + b"\0", good * 2 + b"\0\0"):
        with pytest.raises(NetFTPacketError, match=f"got {len(bad)}"):
            parse_packet(bad)
    with pytest.raises(NetFTPacketError, match="36 bytes, got 72"):
        parse_record(good * 2)
    two = parse_packet(record_bytes(1, 10, 0, [1_000_000] * 6) + record_bytes(2, 11, 0, [2_000_000] * 6))
    assert [r.rdt_sequence for r in two] == [1, 2] and two[1].wrench[0] == 2.0
    assert RECORD_SIZE == 36


def test_the_status_word_names_its_bits() -> None:
    assert status_reason(0) is None and status_bits(0) == ()
    assert status_bits(0x80000002) == (1, 31)
    assert status_reason(0x80000002) == "netft_status 0x80000002 (bits 1, 31)"


@pytest.mark.parametrize(
    "changes, field",
    [
        ({"port": 0}, "port"),
        ({"port": 70000}, "port"),
        ({"port": "49152"}, "port"),
        ({"host": " "}, "host"),
        ({"counts_per_force": 0}, "counts_per_force"),
        ({"counts_per_torque": -1e6}, "counts_per_torque"),
        ({"timeout": 0.0}, "timeout"),
        ({"stale_after": float("nan")}, "stale_after"),
        ({"force_std": -0.1}, "force_std"),
        ({"sample_count": -1}, "sample_count"),
        ({"local_port": 65536}, "local_port"),
        ({"counts_per_force": 1e6}, "counts_per_force"),  # one of the pair: both or neither
        ({"counts_per_torque": 1e3}, "counts_per_torque"),
        ({"http_port": 0}, "http_port"),
        ({"http_timeout": 0.0}, "http_timeout"),
        ({"restart_after_bias": -0.1}, "restart_after_bias"),
    ],
)
def test_a_bad_config_names_its_field(changes, field) -> None:
    with pytest.raises(ValueError, match=f"NetFTConfig.{field}"):
        NetFTConfig(**changes)


def test_the_config_reads_from_a_mapping_and_refuses_unknown_keys() -> None:
    cfg = NetFTConfig.from_dict({"host": "10.0.0.5", "counts_per_force": 1e6, "counts_per_torque": 1e3})
    assert cfg.address == "10.0.0.5:49152" and cfg.counts_per_torque == 1e3
    assert NetFTConfig.from_dict(cfg.to_dict()) == cfg
    with pytest.raises(ConfigError, match="counts_per_force"):
        NetFTConfig.from_dict({"count_per_force": 1e6})
    np.testing.assert_allclose(np.diag(cfg.covariance()), [0.05**2 + 1e-9] * 3 + [0.002**2 + 1e-9] * 3)


# ------------------------------------------------------------------------- 2. streaming
def test_start_streams_estimates_that_keep_the_wrench_source_contract(server) -> None:
    server.rate_hz = 1000.0
    with client_for(server, stale_after=2.0) as ft:  # a loaded test machine may be slow to read
        assert isinstance(ft, WrenchSource)
        first = ft.wait_first(WAIT)
        later = ft.wait_new(first.seq + 5, WAIT)
        assert server.commands[0] == (CMD_START, 0)
        for est in (first, later):
            np.testing.assert_allclose(est.wrench, W, atol=1e-6)
            np.testing.assert_allclose(est.raw, W, atol=1e-6)
            assert est.frame == "sensor" and not est.stale and est.invalid is None
            assert 0.0 <= est.age < 1.0
        assert later.seq > first.seq + 5 and later.t > first.t
        again = ft.read()
        assert again.seq >= later.seq
        s = ft.stats
        assert s.records >= later.seq and s.malformed == s.out_of_order == s.lost == s.status_errors == 0
        assert s.restarts == 1


def test_non_default_counts_are_applied_end_to_end() -> None:
    with FakeNetFT(wrench=W, rate_hz=None, counts_per_force=1e4, counts_per_torque=1e5) as srv:
        ft = started(srv, client_for(srv, counts_per_force=1e4, counts_per_torque=1e5))
        with ft:
            est = push_and_wait(srv, ft)
            np.testing.assert_allclose(est.wrench, W, atol=1e-4)
            assert ft.latest_record.counts == (15000, -22500, 100000, 12500, -50000, 3000)


def test_the_same_estimate_read_twice_keeps_t_and_seq_and_ages(server) -> None:
    clock = FakeClock(100.0)
    with started(server, client_for(server, clock=clock, stale_after=0.1)) as ft:
        assert ft.read() is None  # nothing arrived yet
        est = push_and_wait(server, ft)
        assert est.t == 100.0 and est.age == 0.0 and not est.stale
        clock.t = 100.05
        mid = ft.read()
        assert (mid.t, mid.seq) == (est.t, est.seq) and mid.age == pytest.approx(0.05) and not mid.stale
        clock.t = 100.2
        old = ft.read()
        assert old.seq == est.seq and old.age == pytest.approx(0.2) and old.stale
        new = push_and_wait(server, ft)
        assert new.seq == est.seq + 1 and new.t == 100.2 and not new.stale


def test_bias_zeroes_the_readings_that_follow(server) -> None:
    with started(server, client_for(server)) as ft:
        np.testing.assert_allclose(push_and_wait(server, ft).wrench, W, atol=1e-6)
        ft.bias()
        server.wait_command(2, WAIT)
        assert server.commands == [(CMD_START, 0), (CMD_BIAS, 0)]  # one start: ``with`` after start() asks no more
        np.testing.assert_allclose(push_and_wait(server, ft).wrench, 0.0, atol=1e-9)
        server.set_wrench(W + [0, 0, 3.0, 0, 0, 0])  # a 3 N push after the bias reads as 3 N
        np.testing.assert_allclose(push_and_wait(server, ft).wrench, [0, 0, 3.0, 0, 0, 0], atol=1e-6)


def test_stop_makes_estimates_stale_and_start_streams_again(server) -> None:
    with started(server, client_for(server)) as ft:
        push_and_wait(server, ft, 3)
        ft.stop()
        server.stopped.wait(WAIT)
        assert server.commands[-1] == (CMD_STOP, 0)
        assert not ft.streaming and ft.read().stale  # however fresh, a stopped stream is stale
        server.push()  # the box sends nothing once stopped
        ft.start()
        server.streaming.wait(WAIT)
        est = push_and_wait(server, ft, 2)  # rdt_sequence restarts at 1: not out of order
        assert not est.stale and est.seq == 5
        s = ft.stats
        assert (s.records, s.restarts, s.out_of_order, s.lost) == (5, 2, 0, 0)


def test_a_sample_count_streams_that_many_records() -> None:
    with FakeNetFT(wrench=W, rate_hz=2000.0) as srv, client_for(srv, sample_count=4) as ft:
        est = ft.wait_new(3, WAIT)
        assert srv.commands[0] == (CMD_START, 4)
        with pytest.raises(TimeoutError):
            ft.wait_new(4, 0.3)
        assert est.seq == 4 and ft.stats.records == 4


# ------------------------------------------------------------------------- 3. faults
def test_no_record_gives_a_timeout_error_naming_the_address(server) -> None:
    with started(server, client_for(server, timeout=0.2, stale_after=0.1)) as ft:  # the fake stays silent
        with pytest.raises(TimeoutError, match=f"no record from the Net F/T at 127.0.0.1:{server.port} within 0.2 s"):
            ft.wait_first()
        assert ft.read() is None
        est = push_and_wait(server, ft)  # one record, then silence again
        before = ft.stats.timeouts
        deadline = time.monotonic() + WAIT
        while ft.stats.timeouts == before and time.monotonic() < deadline:
            threading.Event().wait(0.02)
        assert ft.stats.timeouts >= before + 1  # a silent stream is counted (once per timeout) ...
        old = ft.read()
        assert old.seq == est.seq and old.stale and old.age >= 0.2  # ... and its last estimate is stale


def test_nothing_listening_is_a_timeout_with_the_socket_error() -> None:
    srv = FakeNetFT(rate_hz=None)
    port = srv.port
    srv.close()  # the port is free: loopback answers "port unreachable"
    # counts by hand: no web server to read them from either
    with NetFTClient(NetFTConfig(host="127.0.0.1", port=port, timeout=0.3, counts_per_force=1e6,
                                 counts_per_torque=1e6)) as ft:
        with pytest.raises(TimeoutError, match=f"127.0.0.1:{port}"):
            ft.wait_first()
        assert ft.stats.socket_errors >= 1 and isinstance(ft.last_error, ConnectionRefusedError)


def test_malformed_datagrams_are_rejected_and_counted(server) -> None:
    with started(server, client_for(server)) as ft:
        good = push_and_wait(server, ft)
        server.inject("short")
        server.inject("long")
        after = push_and_wait(server, ft, 3)  # two bad datagrams, then a good record
        s = ft.stats
        assert (s.packets, s.malformed, s.records) == (4, 2, 2)
        assert after.seq == good.seq + 1
        np.testing.assert_allclose(after.wrench, W, atol=1e-6)


def test_a_status_error_marks_the_estimate_invalid_and_the_monitor_stops(server) -> None:
    robot = MockStretch(seed=0, sensor=SimSensorConfig.noiseless())
    with started(server, client_for(server, clock=robot.now)) as ft:
        push_and_wait(server, ft)
        server.status = 0x80000004
        server.inject("status")
        bad = push_and_wait(server, ft)
        assert bad.invalid == "netft_status 0x80000004 (bits 2, 31)"
        assert ft.stats.status_errors == 1 and ft.stats.last_status == 0x80000004
        trip = SafetyMonitor(robot).check(bad)
        assert trip is not None and trip.reason == "invalid_estimate" and "bits 2, 31" in trip.detail
        good = push_and_wait(server, ft)
        assert good.invalid is None and ft.stats.last_status == 0
        assert SafetyMonitor(robot).check(good) is None


def test_out_of_order_records_are_dropped_and_lost_ones_counted(server) -> None:
    with started(server, client_for(server)) as ft:
        push_and_wait(server, ft, 3)  # rdt 1, 2, 3
        for fault in ("repeat", "backwards", "skip"):  # rdt 3 again; rdt 0 (4 - 5: older); rdt 5 (4 lost)
            server.inject(fault)
        est = push_and_wait(server, ft, 3)
        s = ft.stats
        assert (s.records, s.out_of_order, s.lost) == (4, 2, 1)
        assert est.seq == 4 and ft.latest_record.rdt_sequence == 5
        # ft_sequence: the two dropped records still used up two sample numbers
        assert s.ft_gaps == 1


def test_sequence_numbers_wrap_around_without_a_false_alarm() -> None:
    with FakeNetFT(wrench=W, rate_hz=None) as srv, started(srv, client_for(srv)) as ft:
        srv._rdt = srv._ft = 0xFFFFFFFE  # the next records are 0xFFFFFFFF, then 0, 1 ... wrap
        est = push_and_wait(srv, ft, 3)
        s = ft.stats
        assert (s.records, s.out_of_order, s.lost, s.ft_gaps) == (3, 0, 0, 0) and est.seq == 3


# ------------------------------------------------------------------------- 4. life cycle
def test_close_ends_the_thread_and_the_socket(server) -> None:
    ft = started(server, client_for(server))
    push_and_wait(server, ft)
    assert len(netft_threads()) == 1 and ft.local_address is not None
    ft.close()
    ft.close()  # idempotent
    assert netft_threads() == [] and ft.local_address is None
    assert server.commands[-1] == (CMD_STOP, 0)
    assert ft.read().stale
    with pytest.raises(NetFTError, match="closed"):
        ft.start()
    with pytest.raises(NetFTError, match="not open"):
        ft.bias()


def test_the_context_manager_closes_on_an_error(server) -> None:
    with pytest.raises(RuntimeError, match="boom"):
        with client_for(server) as ft:
            raise RuntimeError("boom")
    assert netft_threads() == [] and ft.local_address is None
    assert server.commands[-1] == (CMD_STOP, 0)


def test_wait_before_start_is_a_clear_error(server) -> None:
    with pytest.raises(NetFTError, match=f"127.0.0.1:{server.port} is not open"):
        client_for(server).wait_first(0.1)


# ------------------------------------------------------------------------- 5. as a wrench source
class Lockstep(ForwardingDriver):
    """The simulated Stretch with its wrist sensor read through the Net F/T protocol: after each
    driver sleep the fake box sends one record of the robot's true sensor-frame wrench, and
    the sleep returns once the client has it (so the stream keeps pace with simulated time)."""

    def __init__(self, robot: MockStretch, server: FakeNetFT, client: NetFTClient) -> None:
        super().__init__(robot)
        self.server, self.client = server, client

    def publish(self) -> None:
        push_and_wait(self.server, self.client)

    def _sleep(self, seconds: float) -> None:
        self.inner.sleep(seconds)
        self.publish()


def descend(source_kind: str):
    """A 3 N guarded descent onto the bed from 3.4 cm above it; the wrench from the robot's
    noiseless simulated sensor (``"sim"``) or from the Net F/T client (``"netft"``)."""
    robot = MockStretch(seed=0, sensor=SimSensorConfig.noiseless(), lift=0.715)
    config = GuardedMoveConfig(speed=-0.03, stop=StopCondition(force_axis="z", force_threshold=3.0), tare=True,
                               sensor_latency=0.0)
    args = dict(joint="lift", max_travel=0.2, timeout=20.0)
    if source_kind == "sim":
        return robot, guarded_move(robot, robot.wrench_sensor, config, **args), None
    # the box reads what the ATI would (the contact plus the weight change since a level-pose
    # bias) with a little seeded noise, as a real sensor has (a noiseless stream reads as frozen)
    with FakeNetFT(wrench=lambda: robot.true_wrench("sensor"), rate_hz=None, noise_std=(0.02, 0.001), seed=0) as srv:
        ft = started(srv, client_for(srv, clock=robot.now))
        with ft:
            driver = Lockstep(robot, srv, ft)
            driver.publish()
            res = guarded_move(driver, ft, config, **args)
            stats = ft.stats
    return robot, res, stats


def test_the_client_drives_a_guarded_move_to_contact_like_the_simulated_sensor() -> None:
    robot, res, stats = descend("netft")
    assert res.stop_reason == "contact" and res.condition == "force_z", res.error
    assert stats.records > 30 and stats.malformed == stats.out_of_order == stats.lost == stats.status_errors == 0
    _, ref, _ = descend("sim")
    assert ref.stop_reason == "contact" and ref.condition == "force_z"
    # the same bed, felt at the same travel with the same force (the stiff bed: 9.2 N by the
    # third estimate over 3 N) up to the fake's 0.02 N of noise
    assert res.travel_at_trip == pytest.approx(ref.travel_at_trip, abs=1e-3)
    assert res.travel == pytest.approx(ref.travel, abs=1e-3)
    np.testing.assert_allclose(res.trip_force, ref.trip_force, atol=0.1)
    assert netft_threads() == []


def test_a_status_error_mid_move_stops_the_robot(server) -> None:
    robot = MockStretch(seed=0, sensor=SimSensorConfig.noiseless(), lift=0.8)
    server.set_wrench(lambda: robot.true_wrench("sensor"))
    server._noise = np.repeat(np.array([0.02, 0.001]), 3)  # as a real sensor jitters
    with started(server, client_for(server, clock=robot.now)) as ft:
        driver = Lockstep(robot, server, ft)
        driver.publish()
        n = [0]

        def on_cycle(status, est) -> None:
            n[0] += 1
            if n[0] == 10:
                server.inject("status")

        monitor = SafetyMonitor(driver)
        res = guarded_move(driver, ft,
                           GuardedMoveConfig(speed=-0.03, stop=StopCondition(force_axis="z", force_threshold=3.0),
                                             tare=True, sensor_latency=0.0), joint="lift", max_travel=0.2,
                           timeout=20.0, on_cycle=on_cycle, monitor=monitor)
    assert res.stop_reason == "invalid_estimate" and not res.contact
    assert "netft_status 0x80000001 (bits 0, 31)" in monitor.trip.detail
    assert ft.stats.status_errors == 1
    assert not robot.get_status().is_moving()


# ------------------------------------------------------------------------- 6. the box's own scaling
XML = ("<netft><prodname>Net F/T</prodname><cfgcpf>{cpf}</cfgcpf><cfgcpt>{cpt}</cfgcpt>"
       "<scfgfu>{fu}</scfgfu><scfgtu>{tu}</scfgtu></netft>")


def test_the_xml_gives_counts_per_n_and_per_n_m_for_each_unit() -> None:
    s = parse_netftapi2(XML.format(cpf=1000000, cpt=1000, fu="N", tu="N-mm"))
    assert (s.counts_per_force, s.counts_per_torque, s.force_unit, s.torque_unit) == (1e6, 1e3, "N", "N-mm")
    assert s.counts_per_newton == 1e6 and s.counts_per_newton_metre == pytest.approx(1e6)
    # 1,000,000 torque counts of a box in N·mm with 1,000 counts per N·mm: 1000 N·mm = 1 N·m
    rec = parse_record(record_bytes(1, 1, 0, [0, 0, 0, 1_000_000, 0, 0]), s)
    assert rec.wrench[3] == pytest.approx(1.0)
    assert parse_netftapi2(XML.format(cpf=1, cpt=1, fu="N", tu="Nmm")).torque_unit == "N-mm"
    assert parse_netftapi2(XML.format(cpf=1, cpt=1, fu="N", tu="Nm")).torque_unit == "N-m"
    # the imperial box: 1 lbf = 4.4482216152605 N, 1 lbf-in = 0.1129848290276167 N·m
    imp = parse_netftapi2(XML.format(cpf=2000, cpt=3000, fu="lbf", tu="lbf-in"))
    assert imp.counts_per_newton == pytest.approx(2000 / 4.4482216152605, rel=1e-12)
    assert imp.counts_per_newton_metre == pytest.approx(3000 / 0.1129848290276167, rel=1e-12)
    assert TORQUE_UNITS["lbf-ft"] == pytest.approx(1.3558179483314004, rel=1e-12)
    assert FORCE_UNITS["kgf"] == 9.80665 and TORQUE_UNITS["kgf-cm"] == pytest.approx(0.0980665)


@pytest.mark.parametrize("xml, match", [
    (XML.format(cpf=1e6, cpt=1e6, fu="N", tu="ozf-in"), r"torques in 'ozf-in' \(scfgtu in box.xml\).*N-m, N-mm"),
    (XML.format(cpf=1e6, cpt=1e6, fu="pdl", tu="N-m"), r"forces in 'pdl' \(scfgfu in box.xml\)"),
])
def test_an_unknown_unit_in_the_xml_is_refused_by_name(xml, match) -> None:
    with pytest.raises(NetFTUnitError, match=match):
        parse_netftapi2(xml, source="box.xml")


@pytest.mark.parametrize("xml, match", [
    ("<netft><cfgcpf>1000000</cfgcpf></netft>", "box.xml has no cfgcpt"),
    (XML.format(cpf=0, cpt=1e6, fu="N", tu="N-m"), "cfgcpf must be a number > 0, got '0'"),
    (XML.format(cpf="lots", cpt=1e6, fu="N", tu="N-m"), "cfgcpf must be a number > 0, got 'lots'"),
    (XML.format(cpf=1, cpt=1, fu="N", tu=""), "box.xml has no scfgtu"),
    ("<html>404</htm>", "box.xml is not XML"),
])
def test_an_unusable_xml_is_a_clear_error(xml, match) -> None:
    with pytest.raises(NetFTError, match=match):
        parse_netftapi2(xml, source="box.xml")


def test_a_scaling_or_a_config_without_counts_is_refused_by_the_parsers() -> None:
    with pytest.raises(ValueError, match="no counts per N and per N·m"):
        parse_record(record_bytes(1, 1, 0, [0] * 6), NetFTConfig())
    with pytest.raises(ValueError, match="counts_per_torque must be a finite number > 0"):
        NetFTScaling(1e6, 0.0)
    with pytest.raises(NetFTUnitError, match="unknown torque unit 'N-cm'"):
        NetFTScaling(1e6, 1e6, "N", "N-cm")


@pytest.mark.parametrize("force_unit, torque_unit, cpf, cpt", [
    ("N", "N-m", 1e6, 1e6),       # the authors' box
    ("N", "N-mm", 1e6, 1e3),      # torques read 1000 times too large with counts set as per N·m
    ("lbf", "lbf-in", 1e5, 1e5),
    ("kN", "Nm", 1e8, 1e6),
])
def test_the_client_reads_the_box_scaling_at_start_not_before(force_unit, torque_unit, cpf, cpt) -> None:
    with FakeNetFT(wrench=W, rate_hz=None, counts_per_force=cpf, counts_per_torque=cpt,
                   force_unit=force_unit, torque_unit=torque_unit) as srv:
        ft = client_for(srv)
        assert ft.scaling is None and srv.http_requests == []  # nothing fetched when made
        ft = started(srv, ft)
        with ft:
            assert srv.http_requests == ["/netftapi2.xml"]
            assert ft.scaling.source == f"http://127.0.0.1:{srv.http_port}/netftapi2.xml"
            assert (ft.scaling.counts_per_force, ft.scaling.counts_per_torque) == (cpf, cpt)
            est = push_and_wait(srv, ft)
            np.testing.assert_allclose(est.wrench, W, atol=1e-4)  # N and N·m, whatever the box's units
            ft.stop()
            ft.start()  # once per client
            assert srv.http_requests == ["/netftapi2.xml"]
    if torque_unit == "N-mm":  # the box streams 1000 counts per N·mm: 0.125 N·m = 125 N·mm = 125,000 counts
        assert ft.latest_record.counts[3:] == (125_000, -500_000, 30_000)
        # its web page's 1000 "counts per torque" taken as counts per N·m (the old docs): 1000 times too large
        wrong = parse_record(record_bytes(1, 1, 0, ft.latest_record.counts), NetFTConfig(counts_per_force=cpf,
                                                                                          counts_per_torque=cpt))
        np.testing.assert_allclose(wrong.wrench[3:], W[3:] * 1000)


def test_an_unknown_torque_unit_on_the_box_is_refused_before_streaming() -> None:
    with FakeNetFT(wrench=W, rate_hz=None, torque_unit="ozf-in") as srv:
        ft = client_for(srv)
        with pytest.raises(NetFTUnitError, match=r"torques in 'ozf-in' \(scfgtu in http://127.0.0.1:\d+/netftapi2.xml\)"):
            ft.start()
        assert srv.commands == [] and not ft.streaming and ft.local_address is None and netft_threads() == []
        ft.close()


def test_hand_set_counts_override_the_box_and_nothing_is_fetched() -> None:
    with FakeNetFT(wrench=W, rate_hz=None, counts_per_force=1e4, counts_per_torque=1e5, http_mode="404") as srv:
        ft = client_for(srv, counts_per_force=1e4, counts_per_torque=1e5)
        assert ft.scaling == NetFTScaling(1e4, 1e5, "N", "N-m", source="config")
        with started(srv, ft):
            np.testing.assert_allclose(push_and_wait(srv, ft).wrench, W, atol=1e-4)
        assert srv.http_requests == []


@pytest.mark.parametrize("mode, what", [("silent", "no answer within 0.2 s"), ("404", "HTTP 404 Not Found")])
def test_an_unreadable_xml_is_one_error_naming_the_host(mode, what) -> None:
    with FakeNetFT(wrench=W, rate_hz=None, http_mode=mode) as srv:
        ft = client_for(srv, http_timeout=0.2)
        t0 = time.monotonic()
        with pytest.raises(NetFTError, match=f"from http://127.0.0.1:{srv.http_port}/netftapi2.xml: {what}"):
            ft.start()
        assert time.monotonic() - t0 < 2.0 and srv.commands == [] and ft.local_address is None
        ft.close()


# ------------------------------------------------------------------------- 7. bias and sequence numbers
def wait_until(cond, what: str) -> None:
    deadline = time.monotonic() + WAIT
    while not cond():
        assert time.monotonic() < deadline, what
        threading.Event().wait(0.005)


def test_bias_restarts_a_stream_the_box_stopped_on_it() -> None:
    with FakeNetFT(wrench=W, rate_hz=500.0, stop_on_bias=True) as srv, client_for(srv, restart_after_bias=0.1) as ft:
        ft.wait_first(WAIT)
        ft.bias()
        srv.wait_command(3, WAIT)  # the client saw the stream stop, and started it again
        assert srv.commands == [(CMD_START, 0), (CMD_BIAS, 0), (CMD_START, 0)]
        wait_until(lambda: ft.stats.restarts == 2, "no record of the restarted stream")
        est = ft.wait_new(ft.read().seq, WAIT)
        np.testing.assert_allclose(est.wrench, 0.0, atol=1e-9)  # biased, and streaming again
        s = ft.stats
        assert s.bias_restarts == 1 and s.out_of_order == 0 and not est.stale


def test_bias_on_a_stream_that_goes_on_sends_no_start() -> None:
    with FakeNetFT(wrench=W, rate_hz=500.0) as srv, client_for(srv, restart_after_bias=0.5) as ft:
        ft.wait_first(WAIT)
        ft.bias()
        t_bias = time.monotonic()
        wait_until(lambda: time.monotonic() > t_bias + 0.8, "")  # past the watch, records flowing
        est = ft.wait_new(ft.read().seq, WAIT)
        np.testing.assert_allclose(est.wrench, 0.0, atol=1e-9)
        assert srv.commands == [(CMD_START, 0), (CMD_BIAS, 0)] and ft.stats.bias_restarts == 0


def test_a_late_first_record_mid_stream_is_dropped_as_out_of_order(server) -> None:
    with started(server, client_for(server)) as ft:
        push_and_wait(server, ft, 3)  # rdt 1, 2, 3
        server.set_wrench(W * 2)
        server.inject("first")  # rdt 1 again, late from an earlier stream; then rdt 4
        est = push_and_wait(server, ft, 2)
        s = ft.stats
        assert (s.records, s.out_of_order, s.restarts, s.lost) == (4, 1, 1, 0)
        assert ft.latest_record.rdt_sequence == 4 and est.seq == 4
        np.testing.assert_allclose(est.wrench, W * 2, atol=1e-6)


def test_a_restarted_stream_whose_first_record_was_lost_is_taken(server) -> None:
    with started(server, client_for(server)) as ft:
        push_and_wait(server, ft, 3)  # rdt 1, 2, 3
        ft.stop()
        server.stopped.wait(WAIT)
        ft.start()
        server.streaming.wait(WAIT)
        server.inject("skip")  # the new stream's rdt 1 never arrives: rdt 2 first, behind the old 3
        est = push_and_wait(server, ft, 2)
        s = ft.stats
        assert (s.records, s.restarts, s.lost, s.out_of_order) == (5, 2, 1, 0) and est.seq == 5
        assert ft.latest_record.rdt_sequence == 3
