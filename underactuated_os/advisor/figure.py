"""The advisor's figure (matplotlib, headless): the ranked sets' measures, and the best set's measure near its posture.

Left: for the best-ranked sets, the coupling measure and the kinematic measure at the chosen posture and the
margin over the neighbourhood, with the controller's threshold. Right: the best set's coupling measure when one
joint at a time sweeps its range through the posture (the posture and the neighbourhood's radius marked).
"""

from __future__ import annotations

import numpy as np

from ..io import save_figure
from .candidates import joint_box

__all__ = ["plot_advice"]


def plot_advice(advice, path, top: int = 12):
    """Write the advice's figure to ``path`` (format from the suffix); returns the path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    robot = advice.robot
    rows = advice.choices[:top][::-1]
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(13, max(3.5, 0.45 * len(rows) + 1.5)),
                                 gridspec_kw={"width_ratios": [1.1, 1]})
    y = np.arange(len(rows))
    h = 0.27
    ax.barh(y + h, [c.measure for c in rows], h, label="coupling measure at the posture", color="tab:blue")
    ax.barh(y, [c.kinematic for c in rows], h, label="kinematic measure at the posture", color="tab:green")
    ax.barh(y - h, [c.margin for c in rows], h, label=f"margin over a {advice.radius_rad:g} rad ball",
            color="tab:orange")
    ax.axvline(advice.threshold, color="k", ls="--", lw=1, label=f"threshold {advice.threshold:g}")
    ax.set_yticks(y, [c.set.label for c in rows], fontsize=8)
    ax.set_xlim(0, 1.05)
    ax.set_xlabel("measure (0 at a singularity, 1 at best)")
    ax.set_title(f"{robot.name}: passive {', '.join(robot.passive_joints)}", fontsize=10)
    ax.legend(fontsize=7, loc="lower right")

    best = advice.best
    pool = advice.pool
    s = next(i for i, cs in enumerate(pool.sets) if cs.components == best.components)
    lo, hi = joint_box(robot)
    sweep = np.linspace(0.0, 1.0, 81)
    for j, name in enumerate(robot.joint_names):
        pts = np.repeat(best.angles[None], len(sweep), axis=0)
        pts[:, j] = lo[j] + sweep * (hi[j] - lo[j])
        _, dyn = pool.measures(*pool.evaluate(pts))
        ls = "--" if robot.is_passive(name) else "-"
        line, = bx.plot(pts[:, j] - best.angles[j], dyn[:, s], ls, lw=1.2,
                        label=name + (" (passive)" if robot.is_passive(name) else ""))
    bx.axvspan(-advice.radius_rad, advice.radius_rad, color="0.9", lw=0, label="neighbourhood")
    bx.axhline(advice.threshold, color="k", ls="--", lw=1)
    bx.set_xlabel("joint offset from the chosen posture [rad]")
    bx.set_ylabel("coupling measure")
    bx.set_ylim(0, 1.02)
    bx.set_title(f"best: {best.set.label}\n(one joint swept at a time)", fontsize=9)
    bx.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    out = save_figure(fig, path, dpi=110)
    plt.close(fig)
    return out
