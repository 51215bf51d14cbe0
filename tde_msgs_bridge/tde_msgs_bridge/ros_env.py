"""Project defaults for the ROS environment; call before ``import rclpy``."""

import os
import sys
from pathlib import Path

DEFAULT_DOMAIN_ID = 37
# The project's Fast DDS profiles: one writer timing (fastdds_profile.xml, see the comment there),
# and the same with every socket on 127.0.0.1 for LOCALHOST discovery (fastdds_loopback.xml).
FASTDDS_PROFILE = Path(__file__).with_name("fastdds_profile.xml")
FASTDDS_LOOPBACK_PROFILE = Path(__file__).with_name("fastdds_loopback.xml")
FASTDDS_RMWS = ("", "rmw_fastrtps_cpp", "rmw_fastrtps_dynamic_cpp")  # '' : Jazzy's default, Fast DDS


def apply_ros_defaults(environ=os.environ):
    """Keep discovery on this host, pick the project's domain, load the project's Fast DDS
    profile and expose the venv's ament index. Returns ``environ``.

    Values already set in ``environ`` win (setdefault), with one translation: for
    ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` under Fast DDS with no profile of the user's, the
    loopback profile is loaded and the range becomes ``SYSTEM_DEFAULT`` (also over a profile of
    the project's inherited from a parent). The profile then does
    what rmw_fastrtps does for LOCALHOST (peers on 127.0.0.1 only, no multicast) but binds every
    socket to 127.0.0.1, where rmw_fastrtps's own LOCALHOST transport binds them on every
    interface (see fastdds_loopback.xml). A user's own FASTRTPS_DEFAULT_PROFILES_FILE, or another
    RMW, leaves the range as it is. Calling it again changes nothing (a child process inherits
    the translated pair). ``sys.prefix`` is prepended to ``AMENT_PREFIX_PATH`` unless listed.
    """
    environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    environ.setdefault("ROS_DOMAIN_ID", str(DEFAULT_DOMAIN_ID))
    fastdds = environ.get("RMW_IMPLEMENTATION", "") in FASTDDS_RMWS
    ours = environ.get("FASTRTPS_DEFAULT_PROFILES_FILE") in (None, str(FASTDDS_PROFILE), str(FASTDDS_LOOPBACK_PROFILE))
    if (
        fastdds
        and ours
        and environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
        and FASTDDS_LOOPBACK_PROFILE.is_file()
    ):
        environ["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(FASTDDS_LOOPBACK_PROFILE)
        environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "SYSTEM_DEFAULT"
    elif FASTDDS_PROFILE.is_file():
        environ.setdefault("FASTRTPS_DEFAULT_PROFILES_FILE", str(FASTDDS_PROFILE))
    prefixes = [p for p in environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    if sys.prefix not in prefixes:
        environ["AMENT_PREFIX_PATH"] = os.pathsep.join([sys.prefix] + prefixes)
    return environ


MAX_DOMAIN_ID = 232  # Fast DDS: 7400 + 250 * domain + the participant offsets must be a UDP port


def domain_id_problem(environ=os.environ):
    """Why ``ROS_DOMAIN_ID`` in ``environ`` cannot work, or None: an integer in 0..232 (Fast DDS's
    ports), else the nodes fail in their logs only. Unset is fine (apply_ros_defaults sets it)."""
    value = environ.get("ROS_DOMAIN_ID")
    if value is None:
        return None
    try:
        ok = 0 <= int(value) <= MAX_DOMAIN_ID
    except ValueError:
        ok = False
    return (
        None
        if ok
        else (
            f"ROS_DOMAIN_ID must be an integer in 0..{MAX_DOMAIN_ID} (the UDP ports Fast DDS "
            f"derives from it), got {value!r}"
        )
    )


def loopback_only(environ=os.environ) -> bool:
    """Whether ``environ`` keeps this process's DDS traffic on 127.0.0.1: the project's loopback
    profile with the range it needs (what apply_ros_defaults makes of LOCALHOST)."""
    return (
        environ.get("FASTRTPS_DEFAULT_PROFILES_FILE") == str(FASTDDS_LOOPBACK_PROFILE)
        and environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE") == "SYSTEM_DEFAULT"
        and environ.get("RMW_IMPLEMENTATION", "") in FASTDDS_RMWS
    )
