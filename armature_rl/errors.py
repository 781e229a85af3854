"""The one exception type the engine raises for a user's mistake.

Callers (the panel, the command line) catch ``ArmatureRLError`` and show its
message; anything else escaping the engine is a bug and keeps its traceback.
"""


class ArmatureRLError(ValueError):
    """A problem with the user's input, explained in the message."""


class AlphabetFormatError(ArmatureRLError):
    """An alphabet file that cannot be read: the message names the place."""


class ActionStringError(ArmatureRLError):
    """An action string with a character that is not an action digit."""


class OutputError(ArmatureRLError):
    """An output that cannot be written: the run failed, the command was fine."""
