"""Type stubs for the compiled extension ``stewart._core``."""

__version__: str

def _ping() -> str:
    """Return ``"pong"``; proves the extension loaded."""
