"""What a batch item can ask for, and how each output is saved.

Saving follows the output's kind, read from its record (dtype, per-pixel shape, empty value):

    8-bit PNG    uint8 outputs of 1, 3 or 4 channels (colour: RGBA); "radiance" outputs
                 (the global model's components, linear RGB float32) as RGB round(clamp(v)·255),
                 black where NaN (the ray escaped): to look at, the NPZ holds them exactly
    16-bit PNG   scalar outputs: floats in [0, 1] as round(v * 65535) (window depth: 16 of
                 its 24 bits), integers as v - empty, so the empty value is 0 (triangle ids:
                 id + 1, 0 where nothing was drawn; an id over 65534 is an error naming NPZ)
    NPZ          every output, exactly: one <item>.npz holding each asked-for output as the
                 Frame's array (row 0 at the top), written with fixed zip timestamps so that
                 identical frames give identical bytes

File names: <item>.<output>.png and <item>.npz, in the job's output directory.
"""

from __future__ import annotations

import hashlib
import io
import zipfile

import numpy as np

from shaderlab.conventions import to_unorm8
from shaderlab.io.atomic import PNG_COMPRESS_LEVEL
from shaderlab.registry import OUTPUTS

FORMATS = ("png", "npz")
"""How an item's outputs are saved: "png" (each output with a PNG form, by its kind) and
"npz" (all of them, exactly, in one file)."""

PNG16_MAX = 65535


def png_kind(name: str) -> str | None:
    """ "png8", "png16" or None (no PNG form: save it as NPZ) for the output `name`."""
    record = OUTPUTS[name]
    dtype, shape = np.dtype(record.dtype), tuple(record.shape)
    if record.kind == "radiance" or dtype == np.uint8 and shape in ((), (1,), (3,), (4,)):
        return "png8"
    if shape == () and (np.issubdtype(dtype, np.floating) or np.issubdtype(dtype, np.integer)):
        return "png16"
    return None


def check_request(outputs, formats, where: str) -> tuple[tuple, tuple]:
    """(outputs, formats) as tuples of known, distinct names, each output savable in one of
    the formats; a ValueError naming `where` otherwise."""
    outputs = (outputs,) if isinstance(outputs, str) else tuple(outputs)
    formats = (formats,) if isinstance(formats, str) else tuple(formats)
    for what, names, known in (("outputs", outputs, OUTPUTS.names()), ("formats", formats, FORMATS)):
        if not names:
            raise ValueError(f"{where}: {what} is empty; give at least one of {', '.join(known)}")
        for n in names:
            if not isinstance(n, str) or n not in known:
                raise ValueError(f"{where}: unknown {what[:-1]} {n!r}; choose from {', '.join(known)}")
        if len(set(names)) != len(names):
            raise ValueError(f"{where}: {what} names one twice: {list(names)}")
    if "npz" not in formats:
        for n in outputs:
            if png_kind(n) is None:
                raise ValueError(
                    f"{where}: output {n!r} has no PNG form ({OUTPUTS[n].dtype} × "
                    f'{OUTPUTS[n].shape} per pixel); add "npz" to formats'
                )
    return outputs, formats


def file_names(item: str, outputs, formats) -> list[str]:
    """The files an item writes, in a fixed order."""
    names = [f"{item}.{o}.png" for o in outputs if "png" in formats and png_kind(o)]
    if "npz" in formats:
        names.append(f"{item}.npz")
    return names


def png16_values(name: str, array: np.ndarray) -> np.ndarray:
    """The uint16 image that stands for the scalar output `name` in a 16-bit PNG."""
    record = OUTPUTS[name]
    if np.issubdtype(array.dtype, np.floating):
        if array.size and not (np.all(np.isfinite(array)) and array.min() >= 0 and array.max() <= 1):
            raise ValueError(
                f"output {name!r} has values outside [0, 1] (from {array.min():g} to "
                f"{array.max():g}); a 16-bit PNG holds [0, 1]: save it as npz"
            )
        return np.rint(array.astype(np.float64) * PNG16_MAX).astype(np.uint16)
    stored = array.astype(np.int64) - int(record.empty)
    if stored.size and (stored.min() < 0 or stored.max() > PNG16_MAX):
        raise ValueError(
            f"output {name!r} reaches {int(array.max())}, more than a 16-bit PNG holds "
            f'({PNG16_MAX + int(record.empty)} at most); save it as npz (formats = ["npz"])'
        )
    return stored.astype(np.uint16)


def encode_png(name: str, array: np.ndarray) -> bytes:
    from PIL import Image

    if OUTPUTS[name].kind == "radiance":
        image = Image.fromarray(to_unorm8(np.nan_to_num(array)))
    elif png_kind(name) == "png8":
        image = Image.fromarray(np.ascontiguousarray(array.squeeze(), dtype=np.uint8))
    else:
        image = Image.fromarray(png16_values(name, array))  # mode I;16: 16-bit greyscale
    buffer = io.BytesIO()
    image.save(buffer, format="PNG", compress_level=PNG_COMPRESS_LEVEL)
    return buffer.getvalue()


ZIP_EPOCH = (1980, 1, 1, 0, 0, 0)


def encode_npz(arrays: dict) -> bytes:
    """np.savez_compressed's layout (one .npy per array, deflated), with fixed timestamps
    and attributes: the same arrays give the same bytes."""
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        for key, array in arrays.items():
            info = zipfile.ZipInfo(f"{key}.npy", date_time=ZIP_EPOCH)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            npy = io.BytesIO()
            np.lib.format.write_array(npy, np.ascontiguousarray(array), allow_pickle=False)
            archive.writestr(info, npy.getvalue())
    return buffer.getvalue()


def encode(frame, item: str, outputs, formats) -> dict[str, bytes]:
    """{file name: bytes} for an item's frame, in file_names' order."""
    arrays = {}
    for name in outputs:
        array = getattr(frame, name, None)
        if array is None:
            raise ValueError(f"the frame has no {name!r} output")
        arrays[name] = array
    files = {f"{item}.{o}.png": encode_png(o, arrays[o]) for o in outputs if "png" in formats and png_kind(o)}
    if "npz" in formats:
        files[f"{item}.npz"] = encode_npz(arrays)
    return files


def sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def file_sha256(path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def read_png16(path, name: str) -> np.ndarray:
    """A 16-bit PNG written for the scalar output `name`, back as its values: floats as
    v / 65535 (float32), integers with the empty value restored (ids: -1 where nothing)."""
    from PIL import Image

    from shaderlab.io.files import open_regular

    with open_regular(path, "16-bit PNG") as f, Image.open(f) as image:
        stored = np.asarray(image).astype(np.int64)
    record = OUTPUTS[name]
    if np.issubdtype(np.dtype(record.dtype), np.floating):
        return (stored / PNG16_MAX).astype(np.float32)
    return (stored + int(record.empty)).astype(record.dtype)
