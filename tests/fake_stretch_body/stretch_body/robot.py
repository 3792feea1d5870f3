"""``stretch_body.robot.Robot``: builds every device; ``startup()`` starts them, ``stop()`` ends
the session. In this fake the status is pulled from the simulation when it is read, so it is
fresh at every ``get_status()`` (stretch_body's threads pull it at 25 Hz / 15 Hz)."""

import sys

from . import _fake
from .arm import Arm
from .base import Base
from .device import Device
from .end_of_arm import EndOfArm
from .lift import Lift
from .pimu import Pimu


class _Minimal(Device):
    """head and wacc: present, status only."""

    def __init__(self, name, status):
        Device.__init__(self, name)
        self.status = status


class Robot(Device):
    def __init__(self):
        Device.__init__(self, 'robot')
        s = _fake.settings()
        self._fake = _fake.Backend(s)
        _fake._current = self._fake
        self.params = {'model_name': self._fake.model['model_name'], 'tool': self._fake.tool,
                       'use_collision_manager': 0}
        self.robot_params = {'robot': self.params}
        self.pimu = Pimu()
        self.base = Base()
        self.lift = Lift()
        self.arm = Arm()
        self.head = _Minimal('head', {})
        self.wacc = _Minimal('wacc', {'ax': 0.0, 'ay': 0.0, 'az': 0.0, 'a0': 0, 'd0': 0, 'd1': 0, 'd2': 0, 'd3': 0,
                                      'single_tap_count': 0, 'state': 0, 'debug': 0})
        self.end_of_arm = EndOfArm()
        self.devices = {'pimu': self.pimu, 'base': self.base, 'lift': self.lift, 'arm': self.arm,
                        'head': self.head, 'wacc': self.wacc, 'end_of_arm': self.end_of_arm}
        self.status = {name: d.status for name, d in self.devices.items()}

    def startup(self, start_non_dxl_thread=True, start_dxl_thread=True, start_sys_mon_thread=True):
        s = _fake.settings()
        if s.startup_exit:
            print('Robot is using out-of-date parameters')
            sys.exit(1)
        self._file_lock = object()
        for d in self.devices.values():
            d.startup(threaded=False)
        self.status = {name: d.status for name, d in self.devices.items()}
        self._fake.started = True
        self._pull()
        return s.startup_result

    def stop(self):
        self._file_lock  # AttributeError without a startup(), as in stretch_body
        self._fake.started = False

    def _pull(self):
        st = self._fake.sim.get_status()  # one simulated instant for every device
        for name in ('pimu', 'base', 'lift', 'arm', 'end_of_arm'):
            self.devices[name]._fake_pull(st)

    def get_status(self):
        if self._fake.disconnected is not None:
            raise self._fake.disconnected
        if self._fake.started:
            self._pull()
        return self.status.copy()

    def push_command(self):
        for name in ('base', 'arm', 'lift', 'pimu'):
            self.devices[name].push_command()

    def is_homed(self):
        # Robot.is_homed: lift and arm pos_calibrated, and every servo with req_calibration calibrated
        ready = self.lift.motor.status['pos_calibrated'] and self.arm.motor.status['pos_calibrated']
        for j in self.end_of_arm.joints:
            m = self.end_of_arm.motors[j]
            ready = ready and not (m.params['req_calibration'] and not m.is_calibrated)
        return ready

    def is_calibrated(self):
        return self.is_homed()

    def stop_trajectory(self):
        pass
