"""Every file format and option: one typed declaration each, one validation layer, reading and writing."""
