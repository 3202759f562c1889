"""The application: the drillcosim command line and the demo (the main job)."""
