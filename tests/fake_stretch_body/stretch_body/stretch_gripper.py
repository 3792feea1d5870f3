"""The gripper: positions in pct (-100 squeezed, 0 fingertips touching), speeds in the servo's rad/s."""

from . import _fake
from .dynamixel_hello_XL430 import DynamixelHelloXL430

#: servo rad per gripper pct (linear, as stretch_body's pct_to_world_rad is)
_RAD_PER_PCT = 0.0275


class StretchGripper(DynamixelHelloXL430):
    def __init__(self, chain=None, usb=None, name='stretch_gripper'):
        DynamixelHelloXL430.__init__(self, name, chain, usb)
        self.status['pos_pct'] = 0.0
        self.status['gripper_conversion'] = {'aperture_m': 0.0, 'finger_rad': 0.0, 'finger_effort': 0.0,
                                             'finger_vel': 0.0}
        model = _fake.current().model
        r0, r1 = model['gripper_range_t']
        # StretchGripper.pct_max_open: world_rad_to_pct of range_t[1] (SE3 ~178, RE1/RE2 ~54 pct)
        self.pct_max_open = r1 * 100.0 / (model['gripper_zero_t'] - r0) - 100.0
        self.poses = {'zero': 0, 'open': self.pct_max_open, 'close': -100}
        # GripperConversion params (the same on SE3, RE2 and RE1)
        self._conversion = {'open_aperture_m': 0.09, 'closed_aperture_m': 0.0, 'open_robotis': 70.0,
                            'closed_robotis': 0.0, 'finger_length_m': 0.171}

    def startup(self, threaded=True):
        return DynamixelHelloXL430.startup(self, threaded=threaded)

    def pull_status(self, data=None):
        self._fake_pull(self._backend.sim.get_status())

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
        # GripperConversion.get_status: linear in pct, negative when squeezed (no clipping)
        c = self._conversion
        slope = (c['open_aperture_m'] - c['closed_aperture_m']) / (c['open_robotis'] - c['closed_robotis'])
        aperture = slope * (pct - c['closed_robotis']) + c['closed_aperture_m']
        self.status['gripper_conversion'] = {'aperture_m': aperture,
                                             'finger_rad': aperture / 2.0 / c['finger_length_m'],
                                             'finger_effort': self.status['effort'],
                                             'finger_vel': slope * self.status['vel'] / 2.0}

    def get_soft_motion_limits(self):
        # the hard limits from range_t, in world rad
        return [self.pct_to_world_rad(-100.0), self.pct_to_world_rad(self.pct_max_open)]

    def move_to(self, pct, v_r=None, a_r=None):
        DynamixelHelloXL430.move_to(self, self.pct_to_world_rad(pct), v_r, a_r)

    def move_by(self, delta_pct, v_r=None, a_r=None):
        # StretchGripper.move_by: pull_status, then move_to(pos_pct + delta) for any delta, 0 included
        self.pull_status()
        self.move_to(self.status['pos_pct'] + delta_pct, v_r, a_r)
