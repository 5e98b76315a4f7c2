"""The ``nsmo`` command line. It only wires library functions together.

Every :class:`nsmo.NsmoError` is printed as ``nsmo: error: <message>`` on
stderr with exit status 2, never as a traceback.
"""

from __future__ import annotations

import argparse
import sys
from typing import Sequence

from .errors import NsmoError


def _cmd_robots(args: argparse.Namespace) -> int:
    from .robots import available_robots, load_robot

    rows = []
    for entry in available_robots():
        if args.check:
            robot = load_robot(entry.name)
            rows.append((entry.name, str(robot.n), entry.source, entry.description))
        else:
            rows.append((entry.name, entry.source, entry.description))
    header = ("name", "n", "source", "description") if args.check else ("name", "source", "description")
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]
    for r in [header, *rows]:
        print("  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip())
    print("\nAlso accepted wherever a robot name is: a path to any URDF file (with an optional .toml sidecar).")
    return 0


def _cmd_info(args: argparse.Namespace) -> int:
    import numpy as np

    from .robots import load_robot

    robot = load_robot(args.robot)
    q = robot.neutral()
    print(f"{robot.name}: n = {robot.n}, end effector '{robot.end_effector}', gravity {robot.gravity_vector.tolist()}")
    np.set_printoptions(precision=5, suppress=True, linewidth=120)
    for i, jn in enumerate(robot.joint_names):
        print(
            f"  {jn:28s} {robot.joint_types[i]:10s} q in [{robot.q_min[i]:.3g}, {robot.q_max[i]:.3g}]"
            f"  armature {robot.armature[i]:.4g}  viscous {robot.viscous[i]:.3g}  coulomb {robot.coulomb[i]:.3g}"
        )
    print("M(q0) =\n", robot.mass_matrix(q), sep="")
    print("G(q0) =", robot.gravity(q))
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="nsmo", description="Sensorless protective control of manipulators (sliding mode observer).")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("robots", help="list the robots load_robot() accepts")
    p.add_argument("--check", action="store_true", help="load each robot and print its number of joints")
    p.set_defaults(func=_cmd_robots)
    p = sub.add_parser("info", help="print a robot's joints, limits, parameters and M, G at q = 0")
    p.add_argument("robot", help="catalog name or URDF path")
    p.set_defaults(func=_cmd_info)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except NsmoError as exc:
        print(f"nsmo: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("nsmo: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
