"""frames_kin: attitude integration and frame transforms for ROS 2 (pure-Python core)."""

__version__ = '0.1.0'
