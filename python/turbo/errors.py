"""The turbo exception hierarchy. Every error raised by turbo derives from `TurboError`.

Each class also derives from the builtin that fits it, so existing ``except ValueError``
code keeps working.
"""

from __future__ import annotations

__all__ = [
    "TurboError",
    "InputError",
    "ArgumentError",
    "NonFiniteError",
    "OutOfRangeError",
    "ShapeError",
    "GeometryError",
    "PolarError",
    "ParseError",
    "TurboFileError",
    "ConvergenceError",
    "ConfigError",
    "WindFileError",
    "InternalError",
    "OutputLockedError",
    "StaleLockWarning",
    "ShortWindWarning",
    "DeckError",
]


class TurboError(Exception):
    """Base class of every turbo error."""


class InputError(TurboError, ValueError):
    """An argument has a value turbo cannot use.

    A native call that cannot convert an argument notes the argument's name on the error
    ("while processing 'num_envs'"); `add_note` puts that name at the head of the message.
    """

    def add_note(self, note: str, /) -> None:
        head, quote = "while processing '", "'"
        if note.startswith(head) and note.endswith(quote) and self.args and isinstance(self.args[0], str):
            name = note[len(head) : -len(quote)]
            if not self.args[0].startswith(f"{name}"):
                self.args = (f"{name}: {self.args[0]}", *self.args[1:])
        # BaseException.add_note is Python 3.11's; on 3.10 the note goes where 3.11 puts it.
        parent = getattr(super(), "add_note", None)
        if parent is not None:
            parent(note)
        else:
            self.__notes__ = [*getattr(self, "__notes__", []), note]


class ArgumentError(InputError, TypeError):
    """An argument of the wrong type, dtype or kind (a string for a number, a complex array);
    the message names the argument."""


class NonFiniteError(InputError):
    """A NaN or infinite value where a finite number is needed."""


class OutOfRangeError(InputError):
    """A value outside its allowed range (zero or negative wind, a precone of 90 deg, ...)."""


class ShapeError(InputError):
    """Arrays whose lengths or shapes do not match."""


class GeometryError(InputError):
    """Inconsistent blade geometry (stations outside hub..tip, unsorted radii, ...)."""


class PolarError(TurboError, ValueError):
    """An airfoil polar that is too short, unsorted, non-finite or cannot be fitted."""


class ParseError(TurboError, ValueError):
    """A malformed input file; the message starts with `path:line:`."""


class TurboFileError(TurboError, OSError):
    """A file that cannot be read or written."""


class ConvergenceError(TurboError, ArithmeticError):
    """A solver that found no solution."""


class ConfigError(TurboError, ValueError):
    """An unknown option name, or an option of the wrong type."""


class WindFileError(TurboError, ValueError):
    """A malformed wind file; the message names the file and the line, sample or byte offset."""


class InternalError(TurboError, RuntimeError):
    """A bug in turbo: the native core panicked. The message carries the panic's; please report it."""


class OutputLockedError(TurboError, OSError):
    """An output folder another live process holds; the message names the folder and its pid."""


class StaleLockWarning(UserWarning):
    """An output folder's lock left by a process that is gone, taken over."""


class ShortWindWarning(UserWarning):
    """A wind record shorter than the measurement filter takes to settle: the controllers see
    a filtered wind that has not caught up with it, and its summary says little."""


class DeckError(TurboError, ValueError):
    """An OpenFAST deck turbo cannot use: a missing file, an unsupported option or a bad value.

    ``path`` is the file and ``key`` the entry at fault; the message starts with both.
    """

    def __init__(self, path: object, key: str, message: str) -> None:
        self.path = str(path)
        self.key = key
        self.reason = message
        super().__init__(f"{path}: {key}: {message}")

    def __reduce__(self) -> tuple[type[DeckError], tuple[str, str, str]]:
        return (type(self), (self.path, self.key, self.reason))
