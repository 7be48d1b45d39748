"""What is solved, in SI at the interface: run configuration, material samples, units, geometry."""
