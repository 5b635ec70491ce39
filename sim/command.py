"""``probplan demo stacking|sorting --seed S --out DIR [--images]``: record one demonstration.

Writes ``DIR/demo.npz`` (the dataset format of docs/sim.md, one demonstration),
``DIR/plan.txt`` (the executed actions, in the plan format of ``probplan solve``), and with
``--images`` the frames ``DIR/frames/step_000.png`` ... and ``DIR/demo.gif``.  A summary
goes to stdout.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from probplan.errors import InputError


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "domain", choices=("stacking", "sorting"), help="Block Stacking or Object Sorting"
    )
    parser.add_argument("--seed", type=int, default=0, help="the task (unless --ntp) and the scene")
    parser.add_argument("--out", required=True, help="directory to write the demonstration to")
    parser.add_argument("--images", action="store_true", help="render a PNG per state and a GIF")
    parser.add_argument(
        "--size", default="320x240", help="image size WIDTHxHEIGHT (default 320x240)"
    )
    parser.add_argument(
        "--noise", type=float, default=0.0, help="placement noise, std. dev. in metres"
    )
    parser.add_argument("--search", default="astar", help="search of the planner (default astar)")
    parser.add_argument("--heuristic", default="lmcut", help="its heuristic (default lmcut)")
    stacking = parser.add_argument_group("stacking")
    stacking.add_argument("--blocks", type=int, default=8, help="number of cubes (default 8)")
    stacking.add_argument("--towers", action="store_true", help="start from random towers")
    stacking.add_argument(
        "--ntp", metavar="FILE", help="take the task from an NTP task file (stack_2000.json)"
    )
    stacking.add_argument(
        "--task", type=int, help="index of the task in --ntp (default: seed mod count)"
    )
    sorting = parser.add_argument_group("sorting")
    sorting.add_argument("--items", type=int, default=8, help="number of items (default 8)")
    sorting.add_argument(
        "--preplaced", type=int, default=0, help="items that start in a (right or wrong) container"
    )


def run(args: argparse.Namespace) -> int:
    from sim.dataset import Dataset
    from sim.demo import record
    from sim.render import save_frames, save_gif

    size = _image_size(args.size)
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {out}: exists and is not a directory")
    if args.noise < 0:
        raise InputError(f"--noise must not be negative, got {args.noise}")
    env, task, options = _scene(args, size)
    start = time.perf_counter()
    with env:
        demo = record(
            env,
            task,
            seed=args.seed,
            images=args.images,
            search=args.search,
            heuristic=args.heuristic,
            **options,
        )
        vocabulary = env.schemas.vocabulary()
        labels = env.layout.labels()
    elapsed = time.perf_counter() - start
    out.mkdir(parents=True, exist_ok=True)
    written = [Dataset(demo.domain, labels, vocabulary, (demo,)).save(out / "demo.npz")]
    plan_file = out / "plan.txt"
    plan_file.write_text(
        "".join(a + "\n" for a in demo.actions) + f"; cost = {len(demo.actions)} (unit cost)\n"
    )
    written.append(plan_file)
    if demo.images is not None:
        frames = save_frames(list(demo.images), out / "frames")
        written += [
            out / "frames" / f"step_*.png ({len(frames)} frames)",
            save_gif(list(demo.images), out / "demo.gif"),
        ]
    goal = "goal reached" if demo.reached_goal else "GOAL NOT REACHED"
    print(
        f"{args.domain} task {demo.task['name']} (seed {args.seed}): {len(demo.actions)} actions, "
        f"{goal}, {demo.replans} replans, {elapsed:.2f} s"
    )
    for path in written:
        print(f"  wrote {path}")
    return 0 if demo.reached_goal else 12


def _image_size(text: str) -> tuple[int, int]:
    try:
        width, height = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise InputError(f"--size: expected WIDTHxHEIGHT such as 320x240, got {text!r}") from None
    if not (16 <= width <= 4096 and 16 <= height <= 4096):
        raise InputError(f"--size: width and height must be between 16 and 4096, got {text!r}")
    return width, height


def _scene(args: argparse.Namespace, size: tuple[int, int]):
    """The environment, the task (None: drawn from the seed) and the reset options."""
    if args.domain == "sorting":
        if args.ntp is not None or args.task is not None or args.towers:
            raise InputError("--ntp, --task and --towers are options of stacking, not sorting")
        if args.items < 1:
            raise InputError(f"--items must be at least 1, got {args.items}")
        if not 0 <= args.preplaced <= args.items:
            raise InputError(
                f"--preplaced must be between 0 and --items ({args.items}), got {args.preplaced}"
            )
        from sim.sorting import ObjectSortingEnv

        env = ObjectSortingEnv(args.items, placement_noise=args.noise, image_size=size)
        return env, None, {"preplaced": args.preplaced}
    if args.preplaced:
        raise InputError("--preplaced is an option of sorting, not stacking")
    if args.blocks < 1:
        raise InputError(f"--blocks must be at least 1, got {args.blocks}")
    task = None
    if args.ntp is not None:
        from sim.tasks import load_ntp_tasks

        tasks = load_ntp_tasks(args.ntp)
        if not tasks:
            raise InputError(f"--ntp {args.ntp}: the file has no tasks")
        index = args.seed % len(tasks) if args.task is None else args.task
        if not 0 <= index < len(tasks):
            raise InputError(f"--task must be between 0 and {len(tasks) - 1}, got {index}")
        task = tasks[index]
    elif args.task is not None:
        raise InputError("--task picks a task of an --ntp file; give the file too")
    from sim.stacking import BlockStackingEnv

    env = BlockStackingEnv(args.blocks, placement_noise=args.noise, image_size=size)
    return env, task, {"towers": args.towers}
