"""pytest configuration: the suite runs against the installed fwmav wheel."""
