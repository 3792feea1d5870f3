from .dynamixel_hello_XL430 import DynamixelHelloXL430


class WristRoll(DynamixelHelloXL430):
    def __init__(self, chain=None, usb=None, name='wrist_roll'):
        DynamixelHelloXL430.__init__(self, name, chain, usb)
