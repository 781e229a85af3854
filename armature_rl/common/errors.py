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


def one_line(message: object) -> str:
    """The text of a message (or an exception) on one line.

    Leading and trailing whitespace goes; a line break or other control
    character inside (newline, carriage return, U+2028, ...) is shown
    escaped, so a user's own text reads as they typed it.
    """
    return "".join(c if c.isprintable() or c == " " else repr(c)[1:-1] for c in str(message).strip())
