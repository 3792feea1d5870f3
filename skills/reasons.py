"""Why a skill ended, one meaning per reason. A ``str`` enum like
:class:`controllers.StopReason` (whose safety reasons a skill also ends with): each member
equals its value, so results and JSON logs hold the plain string."""

from __future__ import annotations

from robot_io.util.reasons import Reason


class SkillReason(Reason):
    """A skill's own reasons (the safety monitor's are :class:`controllers.StopReason`)."""

    #: The skill did what it set out to do, as far as its sensing can tell.
    DONE = "done"
    #: A guarded motion reached its travel, its timeout or the end of the joint's travel
    #: without the force that ends it (nothing touched).
    NO_CONTACT = "no_contact"
    #: The grasp's descent stopped on the estimate too often without the mean at rest
    #: confirming a contact: the estimate is too noisy there.
    UNCONFIRMED_CONTACT = "unconfirmed_contact"
    #: The closed gripper's aperture is that of an empty grasp.
    NOT_GRASPED = "not_grasped"
    #: The lift did not rise by half the lift height after closing.
    NOT_LIFTED = "not_lifted"
    #: The cover began with a gripper not closed on something.
    NOT_HOLDING_BLANKET = "not_holding_blanket"
    #: The blanket's sliding drag plus the threshold reaches the force limit.
    BLANKET_TOO_HEAVY = "blanket_too_heavy"
    #: A wiped line fell short of its share of the planned length.
    NOT_WIPED = "not_wiped"
    #: A line's start lies beyond what the lift, arm or base reaches.
    OUT_OF_REACH = "out_of_reach"
    #: The noise at rest is too large for the skill's working force under the force limit.
    ESTIMATE_TOO_NOISY = "estimate_too_noisy"


