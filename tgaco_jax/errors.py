"""The project's own error types: bad input, said in the user's terms.

Every check of user input in the package raises :class:`InputError` (a ``ValueError``) or
:class:`InputTypeError` (also a ``TypeError``), so API users catch what they always caught,
and the command line turns exactly these (and file-system errors) into one line on stderr
with exit code 2. Any other exception is a bug and keeps its traceback.
"""

from __future__ import annotations

__all__ = ["InputError", "InputTypeError", "show"]


class InputError(ValueError):
    """A value the user gave is not allowed; the message says what, where, and what is."""


class InputTypeError(InputError, TypeError):
    """A value the user gave has the wrong type (a string where a number belongs, ...)."""


def show(v) -> str:
    """A value as the user wrote it, for a message: NumPy and JAX scalars and arrays as plain
    Python numbers and lists (never ``np.float64(0.41)``)."""
    tolist = getattr(v, "tolist", None)
    if callable(tolist) and hasattr(v, "dtype"):
        try:
            v = tolist()
        except (TypeError, ValueError):
            pass
    return repr(v)
