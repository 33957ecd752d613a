"""`warehouse render FILE -o layout.png`: draw a layout with its zones coloured.

`warehouse render FILE -o run.gif [--policy fm] [--seed 0]`: record one episode of a
policy on the layout's env as an animated GIF instead.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from warehouse.cli.options import DEFAULT_POLICY, path_text, policy_by_name, positive_int, seed_number
from warehouse.errors import WarehouseError


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "render", help="draw a layout (zones coloured) to an image file",
        description="Draw a layout JSON or compiled .npz: racks coloured by zone, highways/aisles light, walls "
                    "dark, delivery locations marked. Needs no display (matplotlib Agg).",
    )
    p.add_argument("file", metavar="FILE", help="layout JSON, compiled .npz, or a shipped layout name")
    p.add_argument("-o", "--output", metavar="OUT", required=True, type=path_text, help="image file (.png, .svg, .pdf)")
    p.add_argument("--dpi", type=positive_int, default=150, help="resolution for raster formats (default 150)")
    p.add_argument("--no-labels", action="store_true", help="omit zone labels and the legend")
    p.add_argument("--policy", default=None,
                   help="for a .gif output: the policy to record, a heuristic or a trained checkpoint (.pt) "
                        "(default: fm for ptg, cta for gtp)")
    p.add_argument("--greedy", action="store_true", help="for a checkpoint: the most probable action, not sampled")
    p.add_argument("--seed", type=seed_number, default=0, help="for a .gif output: episode seed (default 0)")
    p.add_argument("--max-frames", type=positive_int, default=400, help="for a .gif output: frame cap (default 400)")
    p.add_argument("--fps", type=positive_int, default=10, help="for a .gif output: frames per second (default 10)")
    p.add_argument("--verbose", "-v", action="store_true", default=argparse.SUPPRESS,
                   help="print every problem, not only the best match")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from warehouse.compile import load_layout
    from warehouse.render.layout import image_formats, save_layout_image
    suffix = Path(args.output).suffix.lstrip(".").lower()
    if suffix and suffix != "gif" and suffix not in image_formats():   # before the layout is compiled and drawn
        raise WarehouseError(f"-o {args.output}: cannot write .{suffix} images; use .png, .svg, .pdf (a drawing) or "
                             f".gif (an episode); every format: {', '.join(sorted(image_formats() | {'gif'}))}")
    layout = load_layout(args.file)
    if str(args.output).lower().endswith(".gif"):
        return _record(layout, args)
    save_layout_image(layout, args.output, dpi=args.dpi, labels=not args.no_labels)
    print(f"{layout.name}: wrote {args.output}")
    return 0


def _record(layout, args: argparse.Namespace) -> int:
    from warehouse.envs.registry import make_env
    from warehouse.render.episode import record_episode
    name = args.policy or DEFAULT_POLICY.get(layout.paradigm, "random")
    try:   # a checkpoint as run --policy takes it (it was "unknown policy '...latest.pt'")
        policy = policy_by_name(name, layout.paradigm, greedy=args.greedy)
    except ValueError as exc:
        raise WarehouseError(str(exc)) from None
    env = make_env(layout)
    info = record_episode(env, policy, args.seed, args.output, max_frames=args.max_frames, fps=args.fps).info
    pr = (info.get("episode") or {}).get("pick_rate")
    print(f"{layout.name}: {name} episode (seed {args.seed}) written to {args.output}"
          + (f", pick rate {pr:.1f} lines/h" if pr is not None else ""))
    return 0
