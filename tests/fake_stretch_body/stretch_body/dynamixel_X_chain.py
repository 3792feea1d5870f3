from .device import Device


class DynamixelXChain(Device):
    """A chain of Dynamixel servos on one USB port; ``status`` = {joint name: servo status}."""

    def __init__(self, usb, name):
        Device.__init__(self, name)
        self.usb = usb
        self.motors = {}
        self.status = {}

    def add_motor(self, m):
        self.motors[m.name] = m

    def startup(self, threaded=False):
        for name, m in self.motors.items():  # the status fills in at startup (empty before)
            self.status[name] = m.status
        return True

    def pull_status(self):
        for m in self.motors.values():
            m.pull_status()

    def _fake_pull(self, st):
        for m in self.motors.values():
            m._fake_pull(st)
