"""The two kinds of failure the CLI distinguishes (exit status 2 and 1)."""


class BadInput(Exception):
    """The user gave something we cannot use: a scene file, a key, a value, a path.

    The message names the file and key (or line) and what was expected. The
    CLI prints it as ``glintview: error: ...`` and exits with status 2.
    """


class WorkFailed(Exception):
    """The input was fine but the work could not be done (a shader failed, GL failed).

    The CLI prints it and exits with status 1.
    """


class Notice(UserWarning):
    """Something the user should know that does not stop the work: a broken method file left out,
    a ``--set`` that has no effect.

    Raised with :func:`notice` (``warnings.warn``: each message once per
    command); the CLI prints it as ``glintview: warning: ...``.
    """


def notice(text: str) -> None:
    import warnings

    warnings.warn(text, Notice, stacklevel=2)
