"""Path tracking: paths and their reference motion, inverse dynamics, the tracking controller, linearisation, runs on both engines."""
