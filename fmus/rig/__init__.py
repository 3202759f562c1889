"""Rig control: the top drive with its speed controller (TopDrive.fmu) and the auto-driller
of the drawworks (Drawworks.fmu), plug-in drivers of the pipe's rig inputs Omega_0, H_0."""
