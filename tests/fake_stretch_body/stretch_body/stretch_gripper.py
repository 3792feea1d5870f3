"""The gripper: positions in pct (-100 squeezed, 0 fingertips touching), speeds in the servo's rad/s."""

from robot_io.specs import gripper_aperture_m

from .dynamixel_hello_XL430 import DynamixelHelloXL430

#: servo rad per gripper pct (linear, as stretch_body's pct_to_world_rad is)
_RAD_PER_PCT = 0.0275


class StretchGripper(DynamixelHelloXL430):
    def __init__(self, chain=None, usb=None, name='stretch_gripper'):
        DynamixelHelloXL430.__init__(self, name, chain, usb)
        self.status['pos_pct'] = 0.0
        self.status['gripper_conversion'] = {'aperture_m': 0.0, 'finger_rad': 0.0, 'finger_effort': 0.0,
                                             'finger_vel': 0.0}
        self.poses = {'zero': 0, 'open': 100.0, 'close': -100}

    def pct_to_world_rad(self, pct):
        return (pct + 100.0) * _RAD_PER_PCT

    def world_rad_to_pct(self, r):
        return r / _RAD_PER_PCT - 100.0

    def _to_servo(self, value, rate=False):
        return value * _RAD_PER_PCT if rate else self.pct_to_world_rad(value)

    def _from_servo(self, value, rate=False):
        return value / _RAD_PER_PCT if rate else self.world_rad_to_pct(value)

    def _fake_pull(self, st):
        DynamixelHelloXL430._fake_pull(self, st)
        pct = st.position('gripper')
        self.status['pos_pct'] = pct
        self.status['gripper_conversion'] = {'aperture_m': gripper_aperture_m(pct), 'finger_rad': self.status['pos'],
                                             'finger_effort': self.status['effort'], 'finger_vel': self.status['vel']}

    def move_to(self, pct, v_r=None, a_r=None):
        DynamixelHelloXL430.move_to(self, self.pct_to_world_rad(pct), v_r, a_r)

    def move_by(self, delta_pct, v_r=None, a_r=None):
        if self._blocked():
            return
        if delta_pct == 0.0:
            self._backend.sim._joints['gripper'].brake()
            return
        self.move_to(self.status['pos_pct'] + delta_pct, v_r, a_r)

    def set_velocity(self, v_des, a_des=None):
        raise NotImplementedError('the gripper takes position commands only in this fake')
