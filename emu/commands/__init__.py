"""The ``mm5`` subcommands.

Every module in this package that defines ``NAME``, ``HELP``,
``add_arguments(parser)`` and ``run(args) -> int`` becomes a subcommand; a
module that is not there is simply not offered.  ``HELP`` is one or two lines
with an example.  Heavy imports belong inside ``run`` so that ``mm5 --help``
stays quick.
"""
