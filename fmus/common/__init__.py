"""Code shared by the three components: parameter validation and FMI plumbing."""
