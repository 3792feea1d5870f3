from . import _fake
from .dynamixel_X_chain import DynamixelXChain
from .stretch_gripper import StretchGripper
from .wrist_pitch import WristPitch
from .wrist_roll import WristRoll
from .wrist_yaw import WristYaw

_CLASSES = {'wrist_yaw': WristYaw, 'wrist_pitch': WristPitch, 'wrist_roll': WristRoll,
            'stretch_gripper': StretchGripper}


class EndOfArm(DynamixelXChain):
    """The tool's servos (by joint name): commands are written to the servo at once."""

    def __init__(self, name='end_of_arm', usb=None):
        DynamixelXChain.__init__(self, usb=usb or '/dev/hello-dynamixel-wrist', name=name)
        backend = _fake.current()
        self.joints = list(_fake.TOOL_JOINTS[backend.tool])
        for j in self.joints:
            self.add_motor(_CLASSES[j](chain=self, usb=self.usb))

    def startup(self, threaded=True):
        return DynamixelXChain.startup(self, threaded=threaded)

    def get_joint(self, joint_name):
        return self.motors.get(joint_name)

    def move_to(self, joint, x_r, v_r=None, a_r=None):
        self.motors[joint].move_to(x_r, v_r, a_r)

    def move_by(self, joint, x_r, v_r=None, a_r=None):
        self.motors[joint].move_by(x_r, v_r, a_r)

    def set_velocity(self, joint, v_r, a_r=None):
        self.motors[joint].set_velocity(v_r, a_r)
