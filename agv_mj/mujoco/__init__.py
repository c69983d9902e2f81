"""The MuJoCo engine: the vehicle as an MjSpec, the wheel law (native plugin and Python reference), runs and batches."""
