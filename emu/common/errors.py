"""Errors a user can cause, reported as one line and never as a traceback."""


class UserError(Exception):
    """Bad input from the user: a file, a line, an argument.

    The message must say what is wrong and where (file, line, column, or the
    argument's name).  The ``mm5`` command line prints it as one line and
    exits with status 2.
    """


class BudgetExceeded(UserError):
    """A run spent its T-state budget without reaching its end condition."""


#: Exit status of a run stopped by Ctrl-C (128 + SIGINT, as the shells report it).
INTERRUPTED = 130
