"""How a tool stops on bad input: one line, "TOOL: MESSAGE", on stderr, and exit status 1.

The message names the file, the field, what was expected and what was found (the project's error
style), never a traceback.
"""
import sys
from typing import NoReturn


def fail(tool: str, msg: str, status: int = 1) -> NoReturn:
    """Stop the running tool with "TOOL: MSG" on stderr and the exit status (1 unless given). Status 1
    raises SystemExit carrying the message (its `code`), so a caller or a test can read it."""
    if status == 1:
        sys.exit(f"{tool}: {msg}")
    print(f"{tool}: {msg}", file=sys.stderr, flush=True)
    sys.exit(status)
