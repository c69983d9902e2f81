"""Looking at vehicles and runs in Rerun: the drawing from the MuJoCo model, comparisons, the static ``agv-mj view``."""
