from . import robot_params  # noqa: F401 - loading the parameters can exit, as in stretch_body


class Device:
    """Base of every stretch_body device: a name, params, status."""

    def __init__(self, name='', req_params=True):
        self.name = name
        self.params = {}
        self.status = {}

    def startup(self, threaded=False):
        return True

    def stop(self):
        pass

    def push_command(self):
        pass

    def pull_status(self):
        pass
