"""The lazy import of meshcat (and pinocchio's meshcat loader), with an install hint when it is missing.

Meshcat is imported only inside functions, through :func:`import_meshcat`: ``import underactuated_os.viz`` works
without it, and the functions that need it raise an ``ImportError`` that says ``pip install meshcat``.
"""

from __future__ import annotations

__all__ = ["INSTALL_HINT", "import_meshcat", "import_meshcat_visualizer"]

INSTALL_HINT = "pip install meshcat"
"""What installs meshcat."""


def import_meshcat():
    """Import meshcat (lazily) or raise an ImportError saying how to install it."""
    try:
        import meshcat
        import meshcat.animation
        import meshcat.geometry
        import meshcat.path
        import umsgpack  # noqa: F401  (meshcat's own dependency, used to pack commands)
    except ImportError as e:
        raise ImportError(
            f"underactuated_os.viz needs meshcat (and its dependencies): {INSTALL_HINT}. "
            f"Importing it failed with: {e}"
        ) from e
    return meshcat


def import_meshcat_visualizer():
    """Pinocchio's ``MeshcatVisualizer`` class (its mesh and primitive loaders), after meshcat's import."""
    import_meshcat()
    try:
        from pinocchio.visualize import MeshcatVisualizer
    except ImportError as e:  # pragma: no cover - ships with pinocchio
        raise ImportError(f"pinocchio.visualize.MeshcatVisualizer is unavailable ({e}); {INSTALL_HINT}") from e
    return MeshcatVisualizer
