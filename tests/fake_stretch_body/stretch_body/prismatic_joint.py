"""Lift and arm (a stepper through a belt or the telescoping arm). Commands are queued and sent by
``push_command()``, as in stretch_body."""

import math

from . import _fake
from .device import Device
from .stepper import Stepper

_M_PER_MOTOR_RAD = {'lift': 0.0167, 'arm': 0.0157}


class PrismaticJoint(Device):
    def __init__(self, name, usb=None):
        Device.__init__(self, name)
        self._backend = _fake.current()
        model = self._backend.model
        self.motor = Stepper(usb=usb or '/dev/hello-motor-' + name, name='hello-motor-' + name)
        self.motor._fake_set_i_max(model['i_max'][name])
        self.motor.status['pos_calibrated'] = _fake.settings().homed
        self.status = {'timestamp_pc': 0, 'pos': 0.0, 'vel': 0.0, 'force': 0.0, 'motor': self.motor.status}
        spec = self._backend.sim.spec(name)
        self.params = {
            'i_feedforward': model['lift_i_ff'] if name == 'lift' else 0,
            'force_N_per_A': 75.0 if name == 'lift' else 55.9,
            'range_m': [spec.lower, spec.upper],
            'motion': {'default': {'vel_m': spec.default_speed, 'accel_m': spec.default_accel},
                       'max': {'vel_m': spec.max_speed, 'accel_m': spec.max_accel}},
            'contact_models': {'effort_pct': {'contact_thresh_default': [-55.0, 55.0],
                                              'contact_thresh_max': [-90.0, 90.0]}},
        }
        self.i_feedforward = self.params['i_feedforward']
        self._queued = None

    def startup(self, threaded=True):
        return True

    # --- status
    def pull_status(self):
        self._fake_pull(self._backend.sim.get_status())

    def _fake_pull(self, st):
        sim = self._backend.sim
        j = st.joints[self.name]
        k = _M_PER_MOTOR_RAD[self.name]
        self.motor._fake_update(j.position / k, j.velocity / k, st.efforts[self.name + '_effort'], j.moving,
                                self._backend.stepper_runstopped(), sim.now())
        self.status['timestamp_pc'] = self._backend.timestamp()
        self.status['pos'] = j.position
        self.status['vel'] = j.velocity
        self.status['force'] = 0  # Deprecated

    # --- commands (queued)
    def _check(self, contact_thresh_pos_N, contact_thresh_neg_N):
        if contact_thresh_pos_N is not None or contact_thresh_neg_N is not None:
            _fake.deprecated_contact_exit(self.name)

    def _calibrated(self, req_calibration):
        """PrismaticJoint.move_to/move_by/set_velocity: without pos_calibrated a command is logged
        ('Lift not calibrated') and dropped."""
        return not req_calibration or self.motor.status['pos_calibrated']

    def _speeds(self, v_m, a_m):
        m = self.params['motion']
        v = m['default']['vel_m'] if v_m is None else min(abs(v_m), m['max']['vel_m'])
        a = m['default']['accel_m'] if a_m is None else min(abs(a_m), m['max']['accel_m'])
        return v, a

    def move_to(self, x_m, v_m=None, a_m=None, stiffness=None, contact_thresh_pos_N=None, contact_thresh_neg_N=None,
                req_calibration=True, contact_thresh_pos=None, contact_thresh_neg=None):
        self._check(contact_thresh_pos_N, contact_thresh_neg_N)
        if not self._calibrated(req_calibration):
            return
        lo, hi = self.params['range_m']
        self._queued = ('pos', min(max(lo, x_m), hi)) + self._speeds(v_m, a_m)

    def move_by(self, x_m, v_m=None, a_m=None, stiffness=None, contact_thresh_pos_N=None, contact_thresh_neg_N=None,
                req_calibration=True, contact_thresh_pos=None, contact_thresh_neg=None):
        self._check(contact_thresh_pos_N, contact_thresh_neg_N)
        if not self._calibrated(req_calibration):
            return
        self._queued = ('incr', x_m) + self._speeds(v_m, a_m)

    def set_velocity(self, v_m, a_m=None, stiffness=None, contact_thresh_pos_N=None, contact_thresh_neg_N=None,
                     req_calibration=True, contact_thresh_pos=None, contact_thresh_neg=None):
        self._check(contact_thresh_pos_N, contact_thresh_neg_N)
        if not self._calibrated(req_calibration):
            return
        top = self.params['motion']['max']['vel_m']
        self._queued = ('vel', max(-top, min(top, v_m)), self._speeds(None, a_m)[1])

    def push_command(self):
        cmd, self._queued = self._queued, None
        if cmd is None or self._backend.stepper_runstopped():  # the firmware ignores motion while run-stopped
            return
        apply_stepper_command(self._backend.sim, self.name, cmd)


def apply_stepper_command(sim, joint, cmd):
    """Run a queued stepper command on the simulation (fake only)."""
    kind = cmd[0]
    if kind == 'vel':
        sim.set_velocity(joint, cmd[1], cmd[2])
        return
    if kind == 'incr' and cmd[1] == 0.0:  # a zero increment: the motion generator brakes where it is
        sim._joints[joint].brake()
        return
    spec = sim.spec(joint)
    target = cmd[1] if kind == 'pos' else sim.get_status().position(joint) + cmd[1]
    target = min(max(spec.lower, target), spec.upper)
    if math.isfinite(target):
        sim.move_to(joint, target, min(cmd[2], spec.max_speed), min(cmd[3], spec.max_accel))
