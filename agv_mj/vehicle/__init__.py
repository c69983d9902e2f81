"""The thesis's vehicle model shared by both engines: loading, geometry, mass, loads, the wheel law, stability, kinematics."""
