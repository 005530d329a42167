"""frames_kin.ros."""
