"""Errors the simulator raises for bad user input (maps, rulebooks, parameters)."""


class MapError(ValueError):
    """A map could not be built or read.

    The message names the file (when there is one), what is wrong, and how to fix it, so a CLI
    can print ``str(err)`` instead of a traceback.
    """
