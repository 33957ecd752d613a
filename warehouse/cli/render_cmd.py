"""`warehouse render FILE -o layout.png`: draw a layout with its zones coloured."""

from __future__ import annotations

import argparse


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "render", help="draw a layout (zones coloured) to an image file",
        description="Draw a layout JSON or compiled .npz: racks coloured by zone, highways/aisles light, walls "
                    "dark, delivery locations marked. Needs no display (matplotlib Agg).",
    )
    p.add_argument("file", metavar="FILE", help="layout JSON, compiled .npz, or a shipped layout name")
    p.add_argument("-o", "--output", metavar="OUT", required=True, help="image file (.png, .svg, .pdf)")
    p.add_argument("--dpi", type=int, default=150, help="resolution for raster formats (default 150)")
    p.add_argument("--no-labels", action="store_true", help="omit zone labels and the legend")
    p.add_argument("--verbose", "-v", action="store_true", default=argparse.SUPPRESS,
                   help="print every problem, not only the best match")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from warehouse.compile import load_layout
    from warehouse.render.layout import save_layout_image
    layout = load_layout(args.file)
    save_layout_image(layout, args.output, dpi=args.dpi, labels=not args.no_labels)
    print(f"{layout.name}: wrote {args.output}")
    return 0
