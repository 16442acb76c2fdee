"""The one exception a user's mistake becomes: printed as one line, exit status 2."""


class UserError(Exception):
    """Anything the user can fix: a file, a key, a name."""
