"""Errors that mean the user asked for something invalid, and the command line's exit codes.

The exit codes live here, at the bottom of the layers, so every command module can
return them without importing the CLI above it.
"""

#: A user mistake: a bad option, value, name or file (one ``hapticsim: error:`` line).
EXIT_USAGE = 2
#: Ctrl-C, after the finished work has been written (128 + SIGINT).
EXIT_INTERRUPTED = 130


class ConfigError(ValueError):
    """A bad option, value, name or file given by the user; the message says what is valid."""
