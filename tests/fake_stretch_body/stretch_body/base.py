"""The mobile base: translate_by/rotate_by and velocities, queued until ``push_command()``.

As in stretch_body, both wheels take one command (Stepper.set_command on left_wheel and
right_wheel): a later base command replaces the earlier one, before or after push_command."""

import math

from . import _fake
from .device import Device
from .prismatic_joint import apply_stepper_command
from .stepper import Stepper

_WHEEL_RAD_PER_M = 1.0 / 0.0508 * 3.8  # wheel radius 0.0508 m, gear ratio 3.8


class Base(Device):
    def __init__(self, usb_left=None, usb_right=None):
        Device.__init__(self, 'base')
        self._backend = _fake.current()
        i_max = self._backend.model['i_max']['wheel']
        self.left_wheel = Stepper(usb=usb_left or '/dev/hello-motor-left-wheel', name='hello-motor-left-wheel')
        self.right_wheel = Stepper(usb=usb_right or '/dev/hello-motor-right-wheel', name='hello-motor-right-wheel')
        for w in (self.left_wheel, self.right_wheel):
            w._fake_set_i_max(i_max)
        self.params = {'force_N_per_A': 21.18, 'wheel_separation_m': 0.3153, 'wheel_diameter_m': 0.1016}
        self.status = {'timestamp_pc': 0, 'x': 0.0, 'y': 0.0, 'theta': 0.0, 'x_vel': 0.0, 'y_vel': 0.0,
                       'theta_vel': 0.0, 'pose_time_s': 0.0, 'effort': (0.0, 0.0),
                       'left_wheel': self.left_wheel.status, 'right_wheel': self.right_wheel.status,
                       'translation_force': 0, 'rotation_torque': 0}
        self._queued = None  # the wheels' one pending command

    def startup(self, threaded: bool = True) -> bool:
        return True

    def pull_status(self):
        self._fake_pull(self._backend.sim.get_status())

    def _fake_pull(self, st):
        sim = self._backend.sim
        bx, bt = st.joints['base_x'], st.joints['base_theta']
        moving = bx.moving or bt.moving
        half = 0.5 * self.params['wheel_separation_m']
        v_left = (bx.velocity - half * bt.velocity) * _WHEEL_RAD_PER_M
        v_right = (bx.velocity + half * bt.velocity) * _WHEEL_RAD_PER_M
        # the wheels' encoders are continuous (motor rad); the heading below is wrapped
        p_left = (bx.position - half * bt.position) * _WHEEL_RAD_PER_M
        p_right = (bx.position + half * bt.position) * _WHEEL_RAD_PER_M
        for w, p, v in ((self.left_wheel, p_left, v_left), (self.right_wheel, p_right, v_right)):
            w._fake_update(p, v, 0.0, moving, self._backend.stepper_runstopped(), sim.now())
        self.status.update(timestamp_pc=self._backend.timestamp(), x=float(st.extra['odom_x']),
                           # Base.__update_status: theta = (prev_theta + delta_theta) % (2 pi)
                           y=float(st.extra['odom_y']), theta=bt.position % (2.0 * math.pi), x_vel=bx.velocity, y_vel=0.0,
                           theta_vel=bt.velocity, pose_time_s=sim.now(), effort=(0.0, 0.0))

    def translate_by(self, x_m, v_m=None, a_m=None, stiffness=None, contact_thresh_N=None, contact_thresh=None):
        self._check(contact_thresh_N)
        self._queued = [('base_x', ('incr', x_m) + self._speeds('base_x', v_m, a_m))]

    def rotate_by(self, x_r, v_r=None, a_r=None, stiffness=None, contact_thresh_N=None, contact_thresh=None):
        self._check(contact_thresh_N)
        self._queued = [('base_theta', ('incr', x_r) + self._speeds('base_theta', v_r, a_r))]

    def set_translate_velocity(self, v_m, a_m=None, stiffness=None, contact_thresh_N=None, contact_thresh=None):
        self._check(contact_thresh_N)
        self._queued = [('base_x', ('vel', v_m, self._speeds('base_x', None, a_m)[1]))]

    def set_rotational_velocity(self, v_r, a_r=None, stiffness=None, contact_thresh_N=None, contact_thresh=None):
        self._check(contact_thresh_N)
        self._queued = [('base_theta', ('vel', v_r, self._speeds('base_theta', None, a_r)[1]))]

    def set_velocity(self, v_m, w_r, a=None, stiffness=None, contact_thresh_N=None, contact_thresh=None):
        # Base.set_velocity: one wheel speed each from (v_m, w_r), i.e. both motions at once
        self._check(contact_thresh_N)
        self._queued = [('base_x', ('vel', v_m, self._speeds('base_x', None, a)[1])),
                        ('base_theta', ('vel', w_r, self._speeds('base_theta', None, a)[1]))]

    def motor_rad_to_rotate(self, x_r):
        # Base.motor_rad_to_rotate: wheel travel over half the wheel separation
        return (x_r / _WHEEL_RAD_PER_M) / (self.params['wheel_separation_m'] / 2.0)

    def reset_odometry(self):
        raise NotImplementedError('the fake base keeps its odometry')

    def _check(self, contact_thresh_N):
        if contact_thresh_N is not None:
            _fake.deprecated_contact_exit('base')

    def _speeds(self, joint, v, a):
        spec = self._backend.sim.spec(joint)
        return (spec.default_speed if v is None else min(abs(v), spec.max_speed),
                spec.default_accel if a is None else min(abs(a), spec.max_accel))

    def push_command(self):
        cmds, self._queued = self._queued, None
        if cmds is None or self._backend.stepper_runstopped():
            return
        sim = self._backend.sim
        for joint in ('base_x', 'base_theta'):  # the new wheel command replaces whatever ran
            if joint not in [j for j, _ in cmds]:
                sim._joints[joint].brake()
        for joint, cmd in cmds:
            apply_stepper_command(sim, joint, cmd)
