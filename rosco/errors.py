"""Errors a user can act on: the CLI prints them in one line, without a traceback."""


class UserError(Exception):
    """A mistake in a file, a flag or a request; the message says where and what to do."""

    exit_code = 2
