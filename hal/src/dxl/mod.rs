//! Dynamixel bus (issue 4).
