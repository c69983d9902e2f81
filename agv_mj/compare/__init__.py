"""Comparing the engines: cases, per-signal errors, the thesis's claims, reports, Rerun recordings and figures."""
