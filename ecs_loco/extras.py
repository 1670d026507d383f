"""The optional extras of the distribution, and the message a command gives when one is missing.

The core install (esper, numpy, pygltflib) runs the simulation. The rest comes
with an extra of ``pyproject.toml``; a command that needs one checks for it
before it starts its work and names the extra to install.
"""

from __future__ import annotations

import importlib.util

#: Extra name -> the top-level modules it provides (import names, not distribution names).
EXTRAS: dict[str, tuple[str, ...]] = {
    "demo": ("pyglet", "PIL"),
    "plot": ("matplotlib",),
    "fast": ("numba",),
}


class MissingExtraError(ImportError):
    """A feature was asked for whose optional extra is not installed (the message says which to install)."""


def install_hint(extra: str) -> str:
    """The install command for ``extra``, for an installed package and for a checkout.

    Raises ``ValueError`` for a name that is not one of :data:`EXTRAS`.
    """
    if extra not in EXTRAS:
        raise ValueError(f"extra must be one of {sorted(EXTRAS)}, got {extra!r}")
    return f"python -m pip install 'ecs-loco[{extra}]' (in a checkout: python -m pip install -e '.[{extra}]')"


def missing_modules(extra: str) -> list[str]:
    """The modules of ``extra`` that cannot be imported here (empty when the extra is installed)."""
    if extra not in EXTRAS:
        raise ValueError(f"extra must be one of {sorted(EXTRAS)}, got {extra!r}")
    return [name for name in EXTRAS[extra] if importlib.util.find_spec(name) is None]


def missing_message(extra: str, purpose: str) -> str | None:
    """One line saying that ``purpose`` needs ``extra`` and how to install it, or ``None`` when it is installed."""
    missing = missing_modules(extra)
    if not missing:
        return None
    return f"{purpose} needs the '{extra}' extra ({', '.join(missing)} not installed): {install_hint(extra)}"


def require(extra: str, purpose: str) -> None:
    """Raise :class:`MissingExtraError` naming ``extra`` when any of its modules is missing."""
    message = missing_message(extra, purpose)
    if message is not None:
        raise MissingExtraError(message)
