"""Errors that mean the user asked for something invalid (reported in one line by the CLI)."""


class ConfigError(ValueError):
    """A bad option, value, name or file given by the user; the message says what is valid."""
