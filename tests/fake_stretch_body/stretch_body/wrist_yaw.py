from .dynamixel_hello_XL430 import DynamixelHelloXL430


class WristYaw(DynamixelHelloXL430):
    def __init__(self, chain=None, usb=None, name='wrist_yaw'):
        DynamixelHelloXL430.__init__(self, name, chain, usb)

    def startup(self, threaded=True):
        return DynamixelHelloXL430.startup(self, threaded=threaded)
