"""The one exception type that reaches the user as a one-line message."""


class HtmError(Exception):
    """A failure of the work or of its inputs; the message says what is wrong and what to do."""
