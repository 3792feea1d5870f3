"""One Dynamixel joint of the end of arm: commands go to the servo at once (no push_command)."""

from . import _fake
from .device import Device

#: The library's joint for each stretch_body servo name.
_LIBRARY_JOINT = {'wrist_yaw': 'wrist_yaw', 'wrist_pitch': 'wrist_pitch', 'wrist_roll': 'wrist_roll',
                  'stretch_gripper': 'gripper'}


class DynamixelHelloXL430(Device):
    #: present-load ticks per % (XL430); WristPitch reads current at 20.47 ticks per %
    ticks_per_pct = 10.24

    def __init__(self, name, chain=None, usb=None):
        Device.__init__(self, name)
        self._backend = _fake.current()
        self.chain = chain
        self.usb = usb
        self.hw_valid = True
        self.is_calibrated = _fake.settings().homed  # startup(): motor.is_calibrated()
        self.in_vel_mode = False
        self.params = {'req_calibration': 1, 'enable_runstop': 1}
        self.status = {'timestamp_pc': 0, 'comm_errors': 0, 'pos': 0.0, 'vel': 0.0, 'effort': 0.0, 'temp': 30.0,
                       'shutdown': 0, 'hardware_error': 0, 'input_voltage_error': False,
                       'overheating_error': False, 'motor_encoder_error': False, 'electrical_shock_error': False,
                       'overload_error': False, 'stalled': False, 'stall_overload': False, 'pos_ticks': 0,
                       'vel_ticks': 0, 'effort_ticks': 0, 'watchdog_errors': 0}

    @property
    def was_runstopped(self):
        """step_sentry sets it from the pimu's runstop_event, a sentry step late after a reset."""
        return self._backend.servo_runstopped()

    @property
    def _joint(self):
        return _LIBRARY_JOINT[self.name]

    def _effort_name(self):
        return {'wrist_yaw': 'yaw_effort', 'wrist_pitch': 'pitch_effort', 'wrist_roll': 'roll_effort',
                'stretch_gripper': 'gripper_effort'}[self.name]

    def startup(self, threaded=False):
        return True

    def stop(self, close_port=True):
        pass

    def pull_status(self, data=None):
        self._fake_pull(self._backend.sim.get_status())

    def _fake_pull(self, st):
        j = st.joints[self._joint]
        effort = st.efforts[self._effort_name()]
        pos, vel = self._to_servo(j.position), self._to_servo(j.velocity, rate=True)
        self.status.update(timestamp_pc=self._backend.timestamp(), pos=pos, vel=vel, effort=effort,
                           effort_ticks=int(round(effort * self.ticks_per_pct)), pos_ticks=int(pos * 651.9),
                           vel_ticks=int(vel / 0.024))

    def _to_servo(self, value, rate=False):
        return value

    def _from_servo(self, value, rate=False):
        return value

    def _blocked(self):
        """stretch_body returns silently while run-stopped (was_runstopped), without hardware, or
        (move_to, set_velocity) before homing when req_calibration is set."""
        return self.was_runstopped or not self.hw_valid

    def _uncalibrated(self):
        return self.params['req_calibration'] and not self.is_calibrated

    def _speeds(self, v, a):
        spec = self._backend.sim.spec(self._joint)
        v = spec.default_speed if v is None else min(abs(self._from_servo(v, rate=True)), spec.max_speed)
        a = spec.default_accel if a is None else min(abs(self._from_servo(a, rate=True)), spec.max_accel)
        return v, a

    def move_to(self, x_des, v_des=None, a_des=None):
        # DynamixelHelloXL430.move_to: dropped while run-stopped or not calibrated; leaves
        # velocity mode (enable_pos); clipped to the soft limits; the goal position is written
        if self._blocked() or self._uncalibrated():
            return
        self.in_vel_mode = False
        sim = self._backend.sim
        spec = sim.spec(self._joint)
        lo, hi = self.get_soft_motion_limits()
        target = min(max(spec.lower, self._from_servo(min(max(lo, x_des), hi))), spec.upper)
        if abs(target - sim.get_status().position(self._joint)) < 1e-9:  # already there (a servo
            sim._joints[self._joint].brake()  # holds its goal; the sim would wait on a rounding error)
            return
        sim.move_to(self._joint, target, *self._speeds(v_des, a_des))

    def move_by(self, x_des, v_des=None, a_des=None):
        # DynamixelHelloXL430.move_by: a step of 2e-5 rad or less does nothing at all ("avoid
        # drift"); otherwise move_to(present position + step)
        if self._blocked():
            return
        if abs(x_des) > 0.00002:
            self.move_to(self.status['pos'] + x_des, v_des, a_des)

    def set_velocity(self, v_des, a_des=None):
        # DynamixelHelloXL430.set_velocity: velocity mode (enable_velocity_ctrl), clipped to the max
        if self._blocked() or self._uncalibrated():
            return
        self.in_vel_mode = True
        sim = self._backend.sim
        spec = sim.spec(self._joint)
        v = self._from_servo(v_des, rate=True)
        sim.set_velocity(self._joint, max(-spec.max_speed, min(spec.max_speed, v)), self._speeds(None, a_des)[1])

    def quick_stop(self):
        # DynamixelHelloXL430.quick_stop: torque off and on; the servo holds where it is (a servo
        # in velocity mode keeps its goal velocity, so this fake brakes only in position mode)
        if not self.hw_valid:
            return
        if not self.in_vel_mode:
            self._backend.sim._joints[self._joint].brake()

    def get_soft_motion_limits(self):
        spec = self._backend.sim.spec(self._joint)
        return [spec.lower, spec.upper]
