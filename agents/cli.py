"""Command-line helpers shared by train.py and the agents' commands."""

from __future__ import annotations

import ast


def parse_kv(items: list[str] | None) -> dict:
    """``["friction=0.1", "contact_model=patch", "friction=(0.05, 1.0)"]`` -> dict.

    Values are Python literals where they parse as one, strings otherwise."""
    out = {}
    for item in items or []:
        if "=" not in item:
            raise SystemExit(f"--env-kwargs: expected key=value, got {item!r}")
        key, value = item.split("=", 1)
        try:
            out[key] = ast.literal_eval(value)
        except (ValueError, SyntaxError):
            out[key] = value
    return out
