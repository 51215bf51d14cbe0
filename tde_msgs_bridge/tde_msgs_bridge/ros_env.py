"""Project defaults for the ROS environment; call before ``import rclpy``."""
import os
import sys

DEFAULT_DOMAIN_ID = 37


def apply_ros_defaults(environ=os.environ):
    """Keep discovery on this host, pick the project's domain and expose the venv's ament index.

    Values already set in ``environ`` win (setdefault); ``sys.prefix`` is prepended to
    ``AMENT_PREFIX_PATH`` unless already listed. Returns ``environ``.
    """
    environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    environ.setdefault('ROS_DOMAIN_ID', str(DEFAULT_DOMAIN_ID))
    prefixes = [p for p in environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    if sys.prefix not in prefixes:
        environ['AMENT_PREFIX_PATH'] = os.pathsep.join([sys.prefix] + prefixes)
    return environ
