"""The text of ``nsmo robots`` and ``nsmo info``: the catalog as a table, a robot's joints, limits and dynamics."""

from __future__ import annotations

import numpy as np

__all__ = ["catalog_table", "robot_text"]


def catalog_table(rows, with_n: bool) -> str:
    """The catalog (``available_robots()`` entries, or (entry, n) pairs with ``with_n``) as aligned columns."""
    header = ("name", "n", "source", "description") if with_n else ("name", "source", "description")
    cells = [(e.name, str(n), e.source, e.description) if with_n else (e.name, e.source, e.description)
             for e, n in rows]
    widths = [max(len(r[i]) for r in [header, *cells]) for i in range(len(header))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() for r in [header, *cells]]
    return "\n".join(lines) + ("\n\nAlso accepted wherever a robot name is: a path to any URDF file (with an optional "
                               ".toml sidecar).")


def robot_text(robot) -> str:
    """A robot's joints (type, limits, armature, friction) and M, G at its neutral pose, four significant digits."""
    q = robot.neutral()
    lines = [f"{robot.name}: n = {robot.n}, end effector '{robot.end_effector}', gravity {robot.gravity_vector.tolist()}"]
    for i, jn in enumerate(robot.joint_names):
        u = robot.units[i]
        lines.append(
            f"  {jn:28s} {robot.joint_types[i]:10s} q in [{robot.q_min[i]:.3g}, {robot.q_max[i]:.3g}] {u['q']}"
            f"  |v| <= {robot.v_max[i]:.3g} {u['v']}  |tau| <= {robot.tau_max[i]:.3g} {u['tau']}"
            f"  armature {robot.armature[i]:.4g}  viscous {robot.viscous[i]:.3g}  coulomb {robot.coulomb[i]:.3g} {u['tau']}")
    with np.printoptions(linewidth=120, formatter={"float": lambda x: f"{x:10.4g}"}):
        lines.append(f"M(q0) =\n{robot.mass_matrix(q)}")
        lines.append(f"G(q0) = {robot.gravity(q)}")
    return "\n".join(lines)
