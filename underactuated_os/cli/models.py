"""``uos models``: write the bundled arms' URDF files and sidecar specs (how ``urdf/`` is made)."""

from __future__ import annotations

__all__ = ["add_models_command"]


def _cmd_models(args) -> int:
    from ..model.chains import write_bundled_models
    from .common import output_dir

    for p in write_bundled_models(output_dir(args.out)):
        print("wrote", p)
    return 0


def add_models_command(sub) -> None:
    """Register ``models``."""
    s = sub.add_parser("models", help="write the bundled arms (arai2dof, planar3, vertical2) as URDF + .toml")
    s.add_argument("--out", default="urdf", help="output directory (default: urdf)")
    s.set_defaults(func=_cmd_models)
