from .prismatic_joint import PrismaticJoint


class Arm(PrismaticJoint):
    """The telescoping arm: x_m = 0 is retracted, 0.52 extended."""

    def __init__(self, usb=None):
        PrismaticJoint.__init__(self, name='arm', usb=usb)
