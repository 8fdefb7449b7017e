"""Where a URDF's resources (meshes, textures) may be read from: its own folder and its declared packages' folders.

A URDF names files in ``<mesh filename=...>`` (visual and collision) and ``<texture filename=...>``, and a Collada
mesh names its texture images in ``<init_from>``; the viewer reads them and embeds them in the HTML export. A hostile
URDF could name any readable file (``../../x``, ``/home/me/x``, ``package://../..``, a symbolic link leading out),
so every such name is resolved here (symbolic links followed) and accepted only where these rules put it:

- ``package://PKG/REST`` is ``D/PKG/REST`` for the first declared package folder D (``robot.package_dirs``) where
  that file exists, and must stay inside ``D/PKG``, the package's folder (for an example-robot-data arm: the
  installed ``example-robot-data`` folder). PKG is a folder's name (not ``..``, not empty).
- ``file://PATH``, an absolute path and a relative path (to the URDF's folder) must stay inside the URDF's folder.
- A texture named by a Collada mesh (relative to the mesh's folder, or absolute) must stay inside the folder the
  mesh was accepted in.
- Any other scheme (``http://``, ``model://``, ...) is refused.

A name that breaks a rule raises :class:`~underactuated_os.exceptions.ResourcePathError` (the name, where it leads,
the rule). :func:`check_urdf_resources` checks a URDF before anything reads its meshes and returns the folders its
resources were found in; :func:`check_resource_file` checks a file a loader resolved (Pinocchio's ``meshPath``)
against them, and its textures.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from pathlib import Path

from ..exceptions import ResourcePathError, URDFError

__all__ = ["check_resource_file", "check_urdf_resources", "resolve_resource"]

_PACKAGE = "package://"
_FILE = "file://"


def _real(path: str | os.PathLike) -> Path:
    return Path(os.path.realpath(path))


def _inside(path: Path, root: Path) -> bool:
    return path == root or root in path.parents


def resolve_resource(name: str, urdf_path: str | os.PathLike, package_dirs: Sequence[str | os.PathLike]
                     ) -> tuple[Path, Path]:
    """Resolve a resource name of a URDF: ``(the file, the folder it must stay in)``, both with links resolved.

    Raises:
        ResourcePathError: the name breaks a rule (see the module's docstring).
    """
    urdf_path = Path(urdf_path)
    folder = _real(urdf_path.parent)
    roots = [str(folder)] + [str(Path(d)) for d in package_dirs]
    text = name.strip()
    if text.startswith(_PACKAGE):
        package, _, rest = text[len(_PACKAGE):].partition("/")
        if package in ("", ".", "..") or "\\" in package:
            raise ResourcePathError(name, urdf_path, roots, "a package:// path must start with a package's folder "
                                    "name (package://PKG/...), not '..' or an empty name")
        if not package_dirs:
            raise ResourcePathError(name, urdf_path, roots, "it names a package, and no package folder is declared")
        candidates = [(Path(d) / package / rest, _real(Path(d) / package)) for d in package_dirs]
        found = [c for c in candidates if c[0].exists()] or candidates[:1]
        target, root = _real(found[0][0]), found[0][1]
        if not _inside(target, root):
            raise ResourcePathError(name, urdf_path, roots, f"a package:// path must stay inside its package's "
                                    f"folder {root}", resolved=str(target))
        return target, root
    if "://" in text and not text.startswith(_FILE):
        raise ResourcePathError(name, urdf_path, roots, f"the scheme {text.split('://')[0]!r}:// is not read; name "
                                "a file by a relative path or package://")
    plain = text[len(_FILE):] if text.startswith(_FILE) else text
    target = _real(folder / plain)  # an absolute plain path replaces the folder
    if not _inside(target, folder):
        kind = "an absolute path" if Path(plain).is_absolute() else "a relative path"
        raise ResourcePathError(name, urdf_path, roots, f"{kind} must stay inside the URDF's folder {folder} "
                                "(symbolic links are followed)", resolved=str(target))
    return target, folder


def _resource_names(urdf_path: Path) -> list[str]:
    try:
        root = ET.parse(urdf_path).getroot()
    except (ET.ParseError, OSError) as e:
        raise URDFError(str(urdf_path), str(e)) from e
    names = []
    for tag in ("mesh", "texture"):
        for el in root.iter(tag):
            name = el.get("filename")
            if name is not None:
                names.append(name)
    return names


def check_urdf_resources(urdf_path: str | os.PathLike, package_dirs: Sequence[str | os.PathLike]) -> list[Path]:
    """Check every resource name of a URDF (``<mesh>`` and ``<texture>`` filenames) before anything reads them.

    Returns:
        The folders the resources may be read from: the URDF's folder and the package folders its names use.

    Raises:
        ResourcePathError: a name breaks a rule (see the module's docstring).
        URDFError: the URDF is not XML.
    """
    urdf_path = Path(urdf_path)
    roots = [_real(urdf_path.parent)]
    for name in _resource_names(urdf_path):
        _, root = resolve_resource(name, urdf_path, package_dirs)
        if root not in roots:
            roots.append(root)
    return roots


def _collada_references(path: Path) -> list[str]:
    """The ``<init_from>`` texts of a Collada file (images; in COLLADA 1.4 also ids of images, which resolve
    harmlessly inside the mesh's folder).
    """
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError):  # not readable as XML: the loader will fail on it, not read other files
        return []
    return [el.text.strip() for el in root.iter() if isinstance(el.tag, str) and el.tag.endswith("init_from")
            and el.text and el.text.strip()]


def check_resource_file(path: str | os.PathLike, roots: Sequence[Path], *, urdf: str | os.PathLike = "") -> Path:
    """Check a resource file a loader resolved (e.g. Pinocchio's ``meshPath``): inside one of ``roots`` (links
    followed), and, for a Collada mesh, every texture it names inside the same folder.

    Returns:
        The file, links resolved.

    Raises:
        ResourcePathError: the file or one of its textures is outside.
    """
    target = _real(path)
    root = next((r for r in roots if _inside(target, r)), None)
    if root is None:
        raise ResourcePathError(str(path), urdf, roots, "the file the loader found is outside the allowed folders",
                                resolved=str(target))
    if target.suffix.lower() == ".dae":
        for ref in _collada_references(target):
            plain = ref[len(_FILE):] if ref.startswith(_FILE) else ref
            image = _real(target.parent / plain)
            if not _inside(image, root):
                raise ResourcePathError(ref, urdf, [root], f"a texture named by the mesh {target} must stay inside "
                                        f"{root}", resolved=str(image))
    return target
