"""The `--help` formatter of the `collect` commands: argparse's defaults, shown only where they
tell the reader something."""

from __future__ import annotations

import argparse


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """Appends `(default: X)` like argparse's `ArgumentDefaultsHelpFormatter`, except where it
    would say nothing or repeat the help: a None default (the help says what happens then), an
    on/off flag's False, and a help text that already names its default."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        if (
            action.default is None
            or action.default is argparse.SUPPRESS
            or (isinstance(action, argparse._StoreTrueAction) and action.default is False)
            or "default" in text
        ):
            return text
        if isinstance(action.default, float):  # 1/3 s reads 0.3333, not 0.3333333333333333
            return f"{text} (default: {action.default:.4g})"
        return super()._get_help_string(action)
