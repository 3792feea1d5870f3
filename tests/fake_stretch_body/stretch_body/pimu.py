"""The power and IMU board: run-stop, voltages, IMU (only the run-stop does anything here)."""

from . import _fake
from .device import Device


class Pimu(Device):
    def __init__(self, event_reset=False, usb=None):
        Device.__init__(self, 'pimu')
        self._backend = _fake.current()
        self._trigger = None
        self.status = {'voltage': 12.5, 'current': 2.0, 'temp': 30.0, 'cpu_temp': 45.0,
                       'cliff_range': [0.0, 0.0, 0.0, 0.0], 'frame_id': 0, 'timestamp': 0.0, 'at_cliff': [False] * 4,
                       'runstop_event': False, 'bump_event_cnt': 0, 'cliff_event': False, 'fan_on': False,
                       'buzzer_on': False, 'low_voltage_alert': False, 'high_current_alert': False,
                       'over_tilt_alert': False, 'charger_connected': False, 'boot_detected': False,
                       'imu': {'ax': 0.0, 'ay': 0.0, 'az': -9.8, 'gx': 0.0, 'gy': 0.0, 'gz': 0.0, 'mx': 0.0,
                               'my': 0.0, 'mz': 0.0, 'roll': 0.0, 'pitch': 0.0, 'heading': 0.0, 'timestamp': 0.0,
                               'qw': 1.0, 'qx': 0.0, 'qy': 0.0, 'qz': 0.0, 'bump': 0.0},
                       'debug': 0, 'state': 0, 'trace_on': False, 'motor_sync_rate': 0, 'motor_sync_cnt': 0,
                       'motor_sync_queues': 0, 'motor_sync_drop': 0, 'transport': {}, 'current_charge': 0.0,
                       'charger_is_charging': False, 'over_tilt_type': 0}

    def runstop_event_trigger(self):
        self._trigger = True

    def runstop_event_reset(self):
        self._trigger = False

    def startup(self, threaded=False):
        return True

    def push_command(self, exiting=False):
        trigger, self._trigger = self._trigger, None
        if trigger is None:
            return
        b = self._backend
        b.runstop = trigger
        if not trigger:
            b.reset_at = b.sim.now()
        if trigger:
            b.sim.runstop()
        else:
            b.sim.reset_runstop()

    def pull_status(self, exiting=False):
        self._fake_pull(None)

    def _fake_pull(self, st):
        self.status['runstop_event'] = self._backend.runstop
        self.status['timestamp'] = self._backend.sim.now()
