"""The buffers, accessors and images of a checked glTF document, decoded on demand into numpy arrays.

:func:`ecs_loco.gltf.reader.read_document` makes one decoder per file, after
:func:`ecs_loco.gltf.validate.check_document` has put every accessor inside
its view; only files in the model's folder and ``data:`` URIs are read.
"""

from __future__ import annotations

import base64
import io
import pathlib
import re
import urllib.parse

import numpy as np

from ecs_loco.extras import require
from ecs_loco.gltf.validate import COMPONENTS, MAX_TEXTURE_PIXELS, WIDTHS, check_finite, check_indices, value_or

__all__: list[str] = []

_SCHEME = re.compile(r"^[A-Za-z][A-Za-z0-9+.-]*:")


class _Decoder:
    """Buffers, accessors and images of one checked document, decoded on demand."""

    def __init__(self, doc: dict, blob: bytes | None, path: pathlib.Path) -> None:
        self.doc = doc
        self.blob = blob
        self.path = path
        self.where = str(path)
        self._buffers: dict[int, bytes] = {}

    def _uri_bytes(self, uri: str, what: str) -> bytes:
        if uri.startswith("data:"):
            head, sep, payload = uri.partition(",")
            if not sep or not head.endswith(";base64"):
                raise ValueError(f"{self.path}: {what}.uri is a data URI that is not base64")
            try:
                return base64.b64decode(payload, validate=True)
            except ValueError as e:
                raise ValueError(f"{self.path}: {what}.uri has a data URI that is not base64 ({e})") from None
        name = urllib.parse.unquote(uri)
        if _SCHEME.match(name) or pathlib.PurePath(name).is_absolute():
            raise ValueError(f"{self.path}: {what}.uri {uri!r} is not a relative file name: only files in the "
                             "model's folder and data: URIs are read")
        folder = self.path.parent.resolve()
        target = (folder / name).resolve()
        if folder not in target.parents:
            raise ValueError(f"{self.path}: {what}.uri {uri!r} points outside the model's folder")
        if not target.is_file():
            raise ValueError(f"{self.path}: {what}.uri refers to {uri!r}, which is not a file next to it")
        return target.read_bytes()

    def buffer(self, i: int) -> bytes:
        if i not in self._buffers:
            b = self.doc["buffers"][i]
            # The document check made sure a buffer without a uri is the .glb's binary chunk.
            data = self.blob if b.get("uri") is None else self._uri_bytes(b["uri"], f"buffers[{i}]")
            if len(data) < b["byteLength"]:
                raise ValueError(f"{self.path}: buffers[{i}].byteLength: {b['byteLength']} bytes, "
                                 f"but its data holds {len(data)}")
            self._buffers[i] = bytes(data)
        return self._buffers[i]

    def view(self, i: int) -> tuple[bytes, int, int, int | None]:
        v = self.doc["bufferViews"][i]
        return self.buffer(v["buffer"]), value_or(v, "byteOffset", 0), v["byteLength"], v.get("byteStride")

    def accessor(self, i: int) -> np.ndarray:
        """``(count, width)`` (or ``(count,)`` for scalars) as float64 or the integer type.

        The document check has put every element inside its view; sparse
        indices outside the accessor raise ValueError.
        """
        a = self.doc["accessors"][i]
        dtype = np.dtype(COMPONENTS[a["componentType"]]).newbyteorder("<")
        width = WIDTHS[a["type"]]
        count = a["count"]
        if a.get("bufferView") is None:
            out = np.zeros((count, width), dtype)
        else:
            data, offset, _length, stride = self.view(a["bufferView"])
            offset += value_or(a, "byteOffset", 0)
            item = dtype.itemsize * width
            stride = stride or item
            need = offset + stride * (count - 1) + item
            raw = np.frombuffer(data, np.uint8, count=need - offset, offset=offset)
            rows = np.lib.stride_tricks.as_strided(raw, (count, item), (stride, 1))
            out = np.ascontiguousarray(rows).view(dtype).reshape(count, width)
        sparse = a.get("sparse")
        if sparse is not None:
            k = sparse["count"]
            ind, val = sparse["indices"], sparse["values"]
            idx_dtype = np.dtype(COMPONENTS[ind["componentType"]]).newbyteorder("<")
            d, o, _l, _s = self.view(ind["bufferView"])
            idx = np.frombuffer(d, idx_dtype, count=k, offset=o + value_or(ind, "byteOffset", 0)).astype(np.int64)
            check_indices(idx, count, self.where, f"accessors[{i}].sparse.indices", "elements")
            d, o, _l, _s = self.view(val["bufferView"])
            vals = np.frombuffer(d, dtype, count=k * width, offset=o + value_or(val, "byteOffset", 0))
            out = out.copy()
            out[idx] = vals.reshape(k, width)
        if a.get("normalized") and dtype.kind in "iu":
            out = np.maximum(out.astype(np.float64) / np.iinfo(dtype).max, -1.0)
        return out[:, 0] if width == 1 else out

    def floats(self, i: int, path: str) -> np.ndarray:
        """Accessor ``i`` as float64, refused at ``path`` unless every value is finite and of sane magnitude."""
        with np.errstate(invalid="ignore"):  # a signalling NaN in the file is refused just below, not warned about
            values = self.accessor(i).astype(np.float64)
        return check_finite(values, self.where, path)

    def image(self, i: int) -> np.ndarray | None:
        require("demo", "decoding a glTF texture")
        from PIL import Image

        im = self.doc["images"][i]
        if im.get("bufferView") is not None:
            data, offset, length, _ = self.view(im["bufferView"])
            raw = data[offset : offset + length]
        elif im.get("uri"):
            raw = self._uri_bytes(im["uri"], f"images[{i}]")
        else:
            return None
        try:
            with Image.open(io.BytesIO(raw)) as picture:
                w, h = picture.size
                if w * h > MAX_TEXTURE_PIXELS:
                    raise ValueError(f"{w} x {h} pixels, more than {MAX_TEXTURE_PIXELS}")
                return np.asarray(picture.convert("RGBA"))
        except Exception as e:  # noqa: BLE001 - whatever the image library objects to is the file's fault
            raise ValueError(f"{self.path}: images[{i}] cannot be decoded ({e})") from None
