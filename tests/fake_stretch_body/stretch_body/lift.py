from .prismatic_joint import PrismaticJoint


class Lift(PrismaticJoint):
    """The lift: x_m = 0 is down, about 1.1 is up."""

    def __init__(self, usb=None):
        PrismaticJoint.__init__(self, name='lift', usb=usb)
