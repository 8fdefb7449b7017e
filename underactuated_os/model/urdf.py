"""The structure of a URDF file as a tree of links and joints, read from its XML without building a model.

What :func:`~underactuated_os.model.load_robot` decides before Pinocchio sees the file, and what ``uos list``
probes cheaply on every example-robot-data name:

- the root link, and a parent link that no ``<link>`` defines (``parent="world"`` in DFKI's double-pendulum URDFs
  and many others), which is then the fixed base (:meth:`UrdfTree.normalized_xml` adds it);
- the movable joints once some are locked, and the ``<mimic>`` couplings (a follower is locked with its leader, or
  refused with a typed error that names the fix, :meth:`UrdfTree.mimic_locks`);
- whether the movable joints form a serial chain or a tree, and the default tip of a serial chain: the origin of
  its last link (:meth:`UrdfTree.default_tip`).
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from ..exceptions import TipError, UnsupportedJoint, URDFError

__all__ = ["MOVABLE_TYPES", "UrdfJoint", "UrdfTree", "read_urdf_tree"]

MOVABLE_TYPES = ("revolute", "continuous", "prismatic")
"""URDF joint types with one degree of freedom (what the package models)."""


@dataclass(frozen=True)
class UrdfJoint:
    """One ``<joint>`` of a URDF: its name, type, parent and child links, and its ``<mimic>`` coupling.

    ``mimic`` is ``(leader joint, multiplier, offset [rad or m])``: the joint's position is
    ``multiplier * leader + offset``; None when the joint has no ``<mimic>``.
    """

    name: str
    type: str
    parent: str
    child: str
    mimic: tuple[str, float, float] | None = None

    @property
    def movable(self) -> bool:
        """Whether it is a revolute, continuous or prismatic joint."""
        return self.type in MOVABLE_TYPES


@dataclass(frozen=True)
class UrdfTree:
    """The links and joints of a URDF (in file order), its root link and the fixed base it may lack.

    Attributes:
        path: the file (for messages).
        links: the names of the defined links.
        joints: the joints.
        root: the root link (the base).
        missing_base: the name of the root when no ``<link>`` defines it (a ``parent="world"`` with no world
            link), else None; the loader adds it as an empty link, the fixed base.
    """

    path: str
    links: tuple[str, ...]
    joints: tuple[UrdfJoint, ...]
    root: str
    missing_base: str | None = None

    def joint(self, name: str) -> UrdfJoint | None:
        """The joint of that name, or None."""
        return next((j for j in self.joints if j.name == name), None)

    def child_joints(self, link: str) -> list[UrdfJoint]:
        """The joints whose parent is ``link``, in file order."""
        return [j for j in self.joints if j.parent == link]

    def movable_joints(self, locked=()) -> list[str]:
        """Names of the movable joints that are not locked, in file order."""
        locked = set(locked)
        return [j.name for j in self.joints if j.movable and j.name not in locked]

    @property
    def shared_names(self) -> list[str]:
        """Names given both to a link and to a joint (so100's ``gripper``), sorted."""
        return sorted(set(self.links) & {j.name for j in self.joints})

    def leaves(self) -> list[str]:
        """The links without a child joint, in file order."""
        parents = {j.parent for j in self.joints}
        return [name for name in self.links if name not in parents]

    def mimic_locks(self, locked: Mapping[str, float]) -> dict[str, float]:
        """The positions at which the mimic followers of locked leaders are locked too.

        A movable joint with ``<mimic joint="L" multiplier="k" offset="c"/>`` follows ``L``; the package models
        every joint as independent, so a follower is locked at ``k * L + c`` when ``L`` is locked (panda's second
        finger with the first) and the model is refused when ``L`` moves.

        Args:
            locked: the joints locked by the user or the defaults, ``{name: position [rad or m]}``.

        Returns:
            ``{follower: position}`` for the followers not in ``locked`` (their leaders are).

        Raises:
            UnsupportedJoint: a follower whose leader is not locked (the message says what to lock or remove).
        """
        fixed = dict(locked)
        extra: dict[str, float] = {}
        pending = [j for j in self.joints if j.movable and j.mimic is not None and j.name not in fixed]
        while pending:
            progress = False
            for j in list(pending):
                leader, k, c = j.mimic
                lead = self.joint(leader)
                if lead is not None and not lead.movable:
                    value = 0.0  # a fixed leader stays at 0
                elif leader in fixed:
                    value = fixed[leader]
                else:
                    continue
                fixed[j.name] = extra[j.name] = k * value + c
                pending.remove(j)
                progress = True
            if not progress:
                j = pending[0]
                leader, k, c = j.mimic
                raise UnsupportedJoint(
                    f"Joint {j.name!r} of {self.path} mimics joint {leader!r} (<mimic multiplier=\"{k:g}\" "
                    f"offset=\"{c:g}\">), and underactuated_os models every joint as independent. Lock both "
                    f"(lock=[{leader!r}, {j.name!r}], or lock={{{leader!r}: position}} and {j.name!r} follows it), "
                    f"or delete the <mimic> tag to make {j.name!r} an independent joint.")
        return extra

    def _has_movable_below(self, link: str, locked: set[str], memo: dict[str, bool]) -> bool:
        if link not in memo:
            memo[link] = False  # a cycle cannot occur (read_urdf_tree checks), this only guards recursion
            memo[link] = any((j.movable and j.name not in locked) or self._has_movable_below(j.child, locked, memo)
                             for j in self.child_joints(link))
        return memo[link]

    def is_serial(self, locked=()) -> bool:
        """Whether the movable joints (those not in ``locked``) form one chain from the base."""
        try:
            self._end_of_chain(set(locked))
        except _Branch:
            return False
        return True

    def _end_of_chain(self, locked: set[str]) -> str:
        memo: dict[str, bool] = {}
        link = self.root
        while True:
            branches = [j for j in self.child_joints(link)
                        if (j.movable and j.name not in locked) or self._has_movable_below(j.child, locked, memo)]
            if len(branches) > 1:
                raise _Branch(link, [j.child for j in branches])
            if not branches:
                return link
            link = branches[0].child

    def default_tip(self, locked=()) -> str:
        """The tip when none is named: the last link of the serial chain of movable joints (its origin).

        From the child link of the last movable joint, it follows fixed (and locked) joints while they lead to a
        single link, so a tool frame rigidly fixed after the last joint (a ``tool0`` link) is reached.

        Raises:
            TipError: the movable joints branch (a tree: two arms, a hand); the message lists the leaf links.
        """
        locked = set(locked)
        try:
            link = self._end_of_chain(locked)
        except _Branch as b:
            raise TipError(
                f"{self.path} is a tree: its movable joints branch at link {b.link!r} (into {b.children}), so there "
                f"is no 'last link' to use as the end effector. Choose the tip frame with tip='FRAME' (uos: --tip "
                f"FRAME), for instance one of the leaf links {self.leaves()}, or lock the other branches with "
                "lock=[...].") from None
        while len(kids := self.child_joints(link)) == 1:
            link = kids[0].child
        return link

    def normalized_xml(self, element: ET.Element) -> str | None:
        """The URDF text Pinocchio and MuJoCo can read, or None when the file is fine as it is.

        Adds the missing base link (``<link name="world"/>`` for a ``parent="world"`` with no such link) and makes
        relative mesh file names absolute (they were relative to the file, which a text has no directory for).
        ``element`` is the parsed root (it is modified).
        """
        if self.missing_base is None:
            return None
        element.insert(0, ET.Element("link", {"name": self.missing_base}))
        base_dir = Path(self.path).resolve().parent
        for mesh in element.iter("mesh"):
            name = mesh.get("filename", "")
            if name and "://" not in name and not os.path.isabs(name):
                mesh.set("filename", str(base_dir / name))
        return ET.tostring(element, encoding="unicode")


class _Branch(Exception):
    def __init__(self, link: str, children: list[str]):
        self.link, self.children = link, children


def _number(el: ET.Element, key: str, default: float, path: str, joint: str) -> float:
    try:
        return float(el.get(key, default))
    except (TypeError, ValueError):
        raise URDFError(path, f"joint {joint!r}: <mimic {key}={el.get(key)!r}> is not a number") from None


def read_urdf_tree(element: ET.Element, path: str | os.PathLike) -> UrdfTree:
    """The tree of a parsed URDF (``element`` is its ``<robot>``), checked for what would stop the parsers.

    Raises:
        URDFError: a link or joint name used twice, a joint without parent or child, a child link that is not
            defined, a link with two parent joints (a closed chain), several root links, or several undefined
            parent links (only one base may be missing).
    """
    path = str(path)
    links = [el.get("name", "") for el in element.findall("link")]
    dup = sorted({n for n in links if links.count(n) > 1})
    if dup:
        raise URDFError(path, f"link name(s) {dup} are defined more than once; give every <link> its own name")
    joints: list[UrdfJoint] = []
    for el in element.findall("joint"):  # direct children only (<transmission> has <joint> tags too)
        name = el.get("name", "")
        parent, child = el.find("parent"), el.find("child")
        if parent is None or child is None or not parent.get("link") or not child.get("link"):
            raise URDFError(path, f"joint {name!r} needs <parent link=...> and <child link=...>")
        mimic = None
        m = el.find("mimic")
        if m is not None:
            mimic = (m.get("joint", ""), _number(m, "multiplier", 1.0, path, name), _number(m, "offset", 0.0, path,
                                                                                           name))
        joints.append(UrdfJoint(name, el.get("type", ""), parent.get("link"), child.get("link"), mimic))
    names = [j.name for j in joints]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise URDFError(path, f"joint name(s) {dup} are defined more than once; give every <joint> its own name")
    known = set(links)
    children = [j.child for j in joints]
    for j in joints:
        if j.child not in known:
            raise URDFError(path, f"the child link {j.child!r} of joint {j.name!r} is not defined; add "
                                  f"<link name=\"{j.child}\"/> or fix the joint")
    twice = sorted({c for c in children if children.count(c) > 1})
    if twice:
        raise URDFError(path, f"link(s) {twice} are the child of several joints (a closed chain); a URDF is a "
                              "tree: keep one parent joint per link")
    missing = sorted({j.parent for j in joints} - known)
    if len(missing) > 1:
        raise URDFError(path, f"the parent links {missing} of some joints are not defined; define them")
    roots = [n for n in links if n not in set(children)]
    if missing:
        if roots:
            raise URDFError(path, f"links {roots} have no parent joint while joints hang from the undefined link "
                                  f"{missing[0]!r}; connect them or define the link")
        return UrdfTree(path, tuple(links), tuple(joints), missing[0], missing[0])
    if len(roots) != 1:
        raise URDFError(path, f"a URDF has one root link, this one has {len(roots)}: {roots}; connect them by "
                              "joints")
    return UrdfTree(path, tuple(links), tuple(joints), roots[0])
