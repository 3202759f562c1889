"""Co-simulation: system files, the master, FMU builds, other masters (libcosim), records."""
