"""Cohen–Sutherland line clipping. Read README.md; check with
`shaderlab lab check cohen_sutherland THIS_FILE`."""

LEFT, RIGHT, BOTTOM, TOP = 1, 2, 4, 8


def outcode(x, y, rect):
    """The 4-bit region code of (x, y) against rect = (xmin, ymin, xmax, ymax)."""
    # TODO
    raise NotImplementedError("outcode")


def clip_segment(p0, p1, rect):
    """Clip the segment p0–p1 to rect. Returns ((x0, y0), (x1, y1)), the part inside with
    the end from p0's side first, or None when nothing of it is inside."""
    # TODO
    raise NotImplementedError("clip_segment")
