"""The analytic engine: the thesis's model integrated in the body frame (numpy reference)."""
