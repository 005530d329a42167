"""frames_kin.tools."""
