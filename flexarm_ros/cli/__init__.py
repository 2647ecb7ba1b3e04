"""The console scripts' shared argument handling (one thin module per concern)."""


def default_sigpipe() -> None:
    """A tool that prints ends quietly when its reader closes the pipe (`sim --help | head`), as Unix tools
    do, not with a BrokenPipeError; only for output-only commands, never a node (DDS is not a pipe)."""
    import signal

    signal.signal(signal.SIGPIPE, signal.SIG_DFL)
