"""Opening image files that someone else made (baselines, masks, textures): a regular file
of a bounded size (io.files), and a picture whose size, read from its header, is checked
before a pixel is decoded.

A PNG of 20 KB can declare 13000 × 13000 pixels: decoding it costs 4.7 GB and half a
minute before anyone learns that it is the wrong size, and one far larger makes Pillow
raise its own DecompressionBombError, which names neither the file nor the fix.
`open_image` refuses both from the header, naming the file, its size and the limit.
"""

from __future__ import annotations

import contextlib
import os
import warnings

from shaderlab.io.files import MAX_FILE_BYTES, open_regular

MAX_IMAGE_PIXELS = 4096 * 4096
"""The default limit of open_image, in pixels: scene.MAX_PIXELS, the largest frame a render
makes unless told otherwise, so any baseline of a render fits."""


@contextlib.contextmanager
def open_image(
    path,
    what: str = "image",
    max_pixels: int | None = MAX_IMAGE_PIXELS,
    error: type[Exception] = ValueError,
    max_bytes: int | None = MAX_FILE_BYTES,
):
    """The Pillow image of the file `path`, opened lazily (nothing decoded yet), after
    checking that it is a regular file of at most `max_bytes` and that its header declares
    at most `max_pixels` pixels; `error` naming the file otherwise, or when Pillow cannot
    read it. Use it as a context manager: the file stays open while the image is used."""
    from PIL import Image, UnidentifiedImageError

    path = os.fspath(path)
    with open_regular(path, what, error, max_bytes) as f:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", Image.DecompressionBombWarning)  # our limit applies
                image = Image.open(f)
        except Image.DecompressionBombError as exc:
            raise error(
                f"{path}: declares more pixels than Pillow will decode ({exc}); refused before decoding"
            ) from None
        except UnidentifiedImageError:  # its own message names a file descriptor, not the file
            raise error(f"{path}: is not a readable {what} (no image format Pillow knows)") from None
        except (OSError, SyntaxError, EOFError, ValueError) as exc:
            raise error(f"{path}: is not a readable {what} ({type(exc).__name__}: {exc})") from None
        with image:
            width, height = image.size
            if max_pixels is not None and width * height > max_pixels:
                raise error(
                    f"{path}: its header declares {width}×{height} = {width * height:,} pixels, over the "
                    f"{what} limit of {max_pixels:,} (in a file of {os.fstat(f.fileno()).st_size:,} bytes), "
                    f"refused before decoding; pass max_pixels={width * height} to read it as it is"
                )
            yield image
