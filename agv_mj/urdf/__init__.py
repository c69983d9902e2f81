"""Vehicle files from URDF robots: read the joint tree, find the wheel units, mass properties, write (``agv-mj import-urdf``)."""
