"""A stepper's status in stretch_body's layout (lift, arm, the base's wheels)."""

from .device import Device


class Stepper(Device):
    MODE_SAFETY = 0
    MODE_FREEWHEEL = 1
    MODE_HOLD = 2
    MODE_POS_PID = 3
    MODE_VEL_PID = 4
    MODE_POS_TRAJ = 5
    MODE_VEL_TRAJ = 6
    MODE_CURRENT = 7
    MODE_POS_TRAJ_INCR = 8
    MODE_POS_TRAJ_WAYPOINT = 9

    def __init__(self, usb, name=None):
        Device.__init__(self, name)
        self.usb = usb
        self.hw_valid = True
        self.gains = {'iMax_pos': 4.4, 'iMax_neg': -4.4}
        self.status = {
            'mode': 0, 'effort_ticks': 0, 'effort_pct': 0.0, 'current': 0.0, 'pos': 0.0, 'vel': 0.0,
            'err': 0.0, 'diag': 0, 'timestamp': 0.0, 'debug': 0, 'guarded_event': 0, 'transport': {},
            'pos_calibrated': True, 'runstop_on': False, 'near_pos_setpoint': True,
            'near_vel_setpoint': True, 'is_moving': False, 'is_moving_filtered': False,
            'at_current_limit': False, 'is_mg_accelerating': False, 'is_mg_moving': False,
            'calibration_rcvd': True, 'in_guarded_event': False, 'in_safety_event': False,
            'waiting_on_sync': False, 'in_sync_mode': False, 'trace_on': False, 'ctrl_cycle_cnt': 0,
            'waypoint_traj': {'state': 'idle', 'setpoint': None, 'segment_id': 0}, 'voltage': 12.0,
        }

    def _fake_set_i_max(self, i_max):
        """Fake only: the stepper's ``gains`` (stretch_body copies them from its params)."""
        self.gains = {'iMax_pos': i_max, 'iMax_neg': -i_max}

    # mirrors Stepper.current_to_effort_pct / effort_pct_to_current: iMax_pos and iMax_neg
    def startup(self, threaded=False):
        return True

    def push_command(self, exiting=False):
        pass

    def pull_status(self, exiting=False):
        pass

    def current_to_effort_pct(self, i_A):
        if i_A > 0:
            return 100 * max(0.0, min(1.0, i_A / self.gains['iMax_pos']))
        return 100 * min(0.0, max(-1.0, i_A / abs(self.gains['iMax_neg'])))

    def effort_pct_to_current(self, e_pct):
        if e_pct > 0:
            return min(1.0, e_pct / 100.0) * self.gains['iMax_pos']
        return max(-1.0, e_pct / 100.0) * abs(self.gains['iMax_neg'])

    def _fake_update(self, pos_rad, vel_rad, effort_pct, moving, runstop, t):
        """Fill the status from the simulation (fake only)."""
        s = self.status
        current = self.effort_pct_to_current(effort_pct)
        s.update(pos=pos_rad, vel=vel_rad, effort_pct=effort_pct, current=current,
                 effort_ticks=int(round(current * 1000.0 / ((3300 / 255) / (5 * 0.15)))),
                 is_moving=moving, is_moving_filtered=moving, is_mg_moving=moving,
                 near_pos_setpoint=not moving, runstop_on=runstop, timestamp=t,
                 ctrl_cycle_cnt=s['ctrl_cycle_cnt'] + 1)
