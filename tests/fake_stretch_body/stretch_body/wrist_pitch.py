from .dynamixel_hello_XL430 import DynamixelHelloXL430


class WristPitch(DynamixelHelloXL430):
    """The pitch servo (an XM430): its effort is its current, 20.47 ticks per %."""

    ticks_per_pct = 20.47

    def __init__(self, chain=None, usb=None, name='wrist_pitch'):
        DynamixelHelloXL430.__init__(self, name, chain, usb)
