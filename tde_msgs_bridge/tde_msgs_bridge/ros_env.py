"""Project defaults for the ROS environment; call before ``import rclpy``."""
import os
import sys
from pathlib import Path

DEFAULT_DOMAIN_ID = 37
# The project's Fast DDS profile: one writer timing, see the comment in the file.
FASTDDS_PROFILE = Path(__file__).with_name('fastdds_profile.xml')


def apply_ros_defaults(environ=os.environ):
    """Keep discovery on this host, pick the project's domain, load the project's Fast DDS
    profile and expose the venv's ament index.

    Values already set in ``environ`` win (setdefault): a user's own FASTRTPS_DEFAULT_PROFILES_FILE
    replaces ours. ``sys.prefix`` is prepended to ``AMENT_PREFIX_PATH`` unless already listed.
    Returns ``environ``.
    """
    environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    environ.setdefault('ROS_DOMAIN_ID', str(DEFAULT_DOMAIN_ID))
    if FASTDDS_PROFILE.is_file():
        environ.setdefault('FASTRTPS_DEFAULT_PROFILES_FILE', str(FASTDDS_PROFILE))
    prefixes = [p for p in environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    if sys.prefix not in prefixes:
        environ['AMENT_PREFIX_PATH'] = os.pathsep.join([sys.prefix] + prefixes)
    return environ
