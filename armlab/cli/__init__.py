"""The ``armlab`` command line: one module per command."""
