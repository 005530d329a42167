"""Pure maths core (no rclpy, no rosbags): see docs/conventions.md."""
