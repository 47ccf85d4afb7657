"""The project's own error types: bad input, said in the user's terms.

Every check of user input in the package raises :class:`InputError` (a ``ValueError``) or
:class:`InputTypeError` (also a ``TypeError``), so API users catch what they always caught,
and the command line turns exactly these (and file-system errors) into one line on stderr
with exit code 2. Any other exception is a bug and keeps its traceback.
"""

from __future__ import annotations

__all__ = ["InputError", "InputTypeError", "show", "clip", "exact"]


class InputError(ValueError):
    """A value the user gave is not allowed; the message says what, where, and what is."""


class InputTypeError(InputError, TypeError):
    """A value the user gave has the wrong type (a string where a number belongs, ...)."""


def clip(text: str, limit: int = 80) -> str:
    """``text`` cut to at most ``limit`` characters (the cut marked ``...``): a value of a
    100,000 characters is shown by its start, never whole in a one-line message."""
    text = str(text)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def exact(v: float) -> str:
    """A number for a message, short (``%g``) unless that would round it: ``180.0000001``
    is never shown as ``180`` beside an allowed range of ``[0, 180]``."""
    try:
        short = f"{v:g}"
        return short if float(short) == float(v) else repr(float(v))
    except (TypeError, ValueError, OverflowError):
        return repr(v)


def show(v, limit: int = 80) -> str:
    """A value as the user wrote it, for a message: NumPy and JAX scalars and arrays as plain
    Python numbers and lists (never ``np.float64(0.41)``), at most ``limit`` characters."""
    tolist = getattr(v, "tolist", None)
    if callable(tolist) and hasattr(v, "dtype"):
        if getattr(v, "size", 0) > limit:  # never convert a huge array to print its start
            return f"<{v.dtype} array of shape {tuple(v.shape)}>"
        try:
            v = tolist()
        except (TypeError, ValueError):
            pass
    if isinstance(v, list | tuple | dict | set) and len(v) > limit:
        return f"<{type(v).__name__} of {len(v)} items>"
    try:
        return clip(repr(v), limit)
    except RecursionError:
        return f"<a {type(v).__name__} nested too deeply to show>"
