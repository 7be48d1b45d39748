"""Command line: argument parser (``parser``) and the subcommands (``commands``)."""
