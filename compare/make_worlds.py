"""Write random worlds as TOML files (``impso_ompl.world_gen.random_world``).

Usage::

    python -m compare.make_worlds --kind corridor --count 5 --seed 0 --out DIR

writes ``DIR/corridor-0000.toml`` .. ``DIR/corridor-0004.toml`` (world ``i`` uses seed
``seed + i``), checks that each file reads back (``load_world``) as exactly the world
generated, and prints one path per line. Each file's header comment gives the command that
regenerates it.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence

from compare.options import Parser, at_least, out_dir
from impso_ompl.world import load_world
from impso_ompl.world_gen import KINDS, random_world


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(
        prog="python -m compare.make_worlds",
        description="Write random valid, solvable worlds as TOML files.",
    )
    parser.add_argument("--kind", choices=KINDS, default="clutter", help="world family")
    parser.add_argument("--count", type=at_least(0), default=1, help="number of worlds")
    parser.add_argument("--seed", type=at_least(0), default=0, help="first seed; world i: seed + i")
    parser.add_argument("--size", type=float, default=100.0, help="side of the square map")
    parser.add_argument("--n-obstacles", type=int, default=15, help="rectangles per world")
    parser.add_argument(
        "--robot-radius", type=float, default=None, help="disc radius (default size / 400)"
    )
    parser.add_argument("--out", type=out_dir, required=True, help="output directory")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    radius = "" if args.robot_radius is None else f" --robot-radius {args.robot_radius!r}"
    for seed in range(args.seed, args.seed + args.count):
        try:
            world = random_world(
                seed,
                size=args.size,
                n_obstacles=args.n_obstacles,
                kind=args.kind,
                robot_radius=args.robot_radius,
            )
        except ValueError as exc:
            parser.error(str(exc))
        path = args.out / f"{args.kind}-{seed:04d}.toml"
        command = (
            f"python -m compare.make_worlds --kind {args.kind} --count 1 --seed {seed} "
            f"--size {args.size!r} --n-obstacles {args.n_obstacles}{radius} --out DIR"
        )
        world.save(path, comment=f"Random world, regenerate with:\n  {command}")
        if load_world(path) != world:  # the writer must round-trip exactly
            raise RuntimeError(f"{path}: does not read back as the world written")
        print(path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
