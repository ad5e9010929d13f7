"""What the ``agents`` command lines share: help formatting, the trust note, notices."""

from __future__ import annotations

import argparse
import sys

__all__ = ["TRUST_EPILOG", "HelpFormatter", "notice"]

TRUST_EPILOG = """\
trust: a saved model and its statistics are code, not data. SB3 unpickles parts of a
model .zip and vecnormalize.pkl is a raw pickle: loading either can run anything.
Load only models and statistics you made (or trust as you would a script); statistics
are read from vecnormalize.npz (plain arrays, no unpickling) when it exists. A
hyperparameter file may name only env wrappers from agents.wrappers, crane_gym.wrappers
and gymnasium.wrappers, and only torch.nn / torch.optim classes in its kwargs strings."""


class HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Appends ``(default: X)`` only where X is the real default: never for ``None``
    (the help text then says where the value comes from), empty lists or flags."""

    def _get_help_string(self, action):
        text = action.help or ""
        default = action.default
        if (
            "%(default)" in text
            or "default:" in text
            or (action.nargs == 0 and not isinstance(action, argparse.BooleanOptionalAction))
            or default is None
            or default is argparse.SUPPRESS
            or default == []
            or not action.option_strings
        ):
            return text
        return f"{text} (default: %(default)s)"


def notice(prog: str, message: str) -> None:
    """One line on stderr, argparse style (``prog: note: ...``)."""
    print(f"{prog}: note: {message}", file=sys.stderr)
