"""Generated protobuf modules of the Waymo Open Motion Scenario (see README.md)."""
