"""The errors zoco raises for bad input: each message names the file, field or element at fault."""


class ConfigError(ValueError):
    """A malformed or invalid config file or value; the message names the field."""


class PlanError(ValueError):
    """An invalid contact plan or plan file; the message says what and where."""
