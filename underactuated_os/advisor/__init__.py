"""The controllability advisor: candidate active-component sets of an arm, and postures that keep them regular.

:func:`advise` ranks the sets and finds their postures; :func:`regular_sets` lists the sets regular at one
configuration (what a :class:`~underactuated_os.exceptions.DynamicSingularityError` names).
"""

from .candidates import ComponentSet, SetPool, candidate_sets, joint_box, regular_sets
from .search import DEFAULT_RADIUS_RAD, Advice, Choice, advise

__all__ = [
    "DEFAULT_RADIUS_RAD",
    "Advice",
    "Choice",
    "ComponentSet",
    "SetPool",
    "advise",
    "candidate_sets",
    "joint_box",
    "regular_sets",
]
