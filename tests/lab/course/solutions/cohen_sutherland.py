LEFT, RIGHT, BOTTOM, TOP = 1, 2, 4, 8


def outcode(x, y, rect):
    xmin, ymin, xmax, ymax = rect
    code = 0
    if x < xmin:
        code |= LEFT
    elif x > xmax:
        code |= RIGHT
    if y < ymin:
        code |= BOTTOM
    elif y > ymax:
        code |= TOP
    return code


def clip_segment(p0, p1, rect):
    xmin, ymin, xmax, ymax = rect
    (x0, y0), (x1, y1) = p0, p1
    c0, c1 = outcode(x0, y0, rect), outcode(x1, y1, rect)
    while True:
        if c0 == 0 and c1 == 0:
            return (x0, y0), (x1, y1)
        if c0 & c1:
            return None
        c = c0 or c1
        if c & TOP:
            x, y = x0 + (x1 - x0) * (ymax - y0) / (y1 - y0), ymax
        elif c & BOTTOM:
            x, y = x0 + (x1 - x0) * (ymin - y0) / (y1 - y0), ymin
        elif c & RIGHT:
            x, y = xmax, y0 + (y1 - y0) * (xmax - x0) / (x1 - x0)
        else:
            x, y = xmin, y0 + (y1 - y0) * (xmin - x0) / (x1 - x0)
        if c == c0:
            x0, y0, c0 = x, y, outcode(x, y, rect)
        else:
            x1, y1, c1 = x, y, outcode(x, y, rect)
