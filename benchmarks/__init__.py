"""Benchmarks of coopdyn against Pinocchio and MuJoCo (run ``make bench``)."""
