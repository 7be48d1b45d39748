"""The version of maepetsc (one place: the package, the runs' records and the command line read it)."""
__version__ = "0.1.0"
