"""The save-file container: a numpy ``.npz`` archive with a JSON manifest, never code.

A save is a tree of plain data: dicts with string keys, lists, strings, ints,
finite floats, bools, ``None`` and numpy arrays of numbers or bools. :func:`pack`
writes it as a zip archive (an ``.npz``: ``np.load(..., allow_pickle=False)``
opens it) holding

- ``manifest.json``: ``{"format", "version", "arrays", "data"}`` where ``data``
  is the tree with every array replaced by ``{"$array": name}`` and ``arrays``
  gives each array's ``dtype`` and ``shape``;
- ``<name>.npy``: one member per array, in numpy's ``.npy`` format.

:func:`unpack` reads it back without ever unpickling: it opens the archive
itself, checks the member list, sizes and CRCs, reads each ``.npy`` header
(object and structured dtypes are refused, as ``allow_pickle=False`` does) and
checks it against the manifest before reading the data. Anything else (a
pickle, a truncated or altered file, an archive of another format or a newer
version) raises ``ValueError`` saying what is wrong. The bytes :func:`pack`
writes depend only on the tree (fixed member times), so equal saves are equal
files.
"""

from __future__ import annotations

import io
import json
import math
import struct
import zipfile
import zlib
from typing import Any

import numpy as np

__all__ = ["MAX_BYTES", "pack", "unpack"]

#: Largest total size (bytes, uncompressed) :func:`unpack` accepts by default: a guard
#: against archives that inflate without bound.
MAX_BYTES = 1 << 30

_MANIFEST = "manifest.json"
_ARRAY = "$array"
#: Member timestamp: the zip format's earliest date, so the bytes do not depend on when they were written.
_EPOCH = (1980, 1, 1, 0, 0, 0)
#: numpy kinds a save may hold: bool, signed and unsigned ints, floats.
_KINDS = "biuf"
_READ_ERRORS = (
    zipfile.BadZipFile,
    zipfile.LargeZipFile,
    zlib.error,
    EOFError,
    OSError,
    struct.error,
    NotImplementedError,
    RuntimeError,
    OverflowError,
    UnicodeDecodeError,
    KeyError,
    IndexError,
    TypeError,
    ValueError,
)


def pack(tree: dict[str, Any], fmt: str, version: int) -> bytes:
    """``tree`` as archive bytes labelled ``fmt`` / ``version`` (see the module docstring).

    Raises TypeError for a value that is not plain data (naming where it is),
    ValueError for a non-finite float outside an array or an array of a kind
    other than bool, int, uint or float.
    """
    arrays: dict[str, np.ndarray] = {}
    data = _encode(tree, arrays, "snapshot")
    manifest = {
        "format": fmt,
        "version": int(version),
        "arrays": {k: {"dtype": a.dtype.str, "shape": list(a.shape)} for k, a in arrays.items()},
        "data": data,
    }
    text = json.dumps(manifest, allow_nan=False, separators=(",", ":"), sort_keys=False).encode()
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        zf.writestr(_member(_MANIFEST), text)
        for name, a in arrays.items():
            npy = io.BytesIO()
            np.lib.format.write_array(npy, np.ascontiguousarray(a), allow_pickle=False)
            zf.writestr(_member(name + ".npy"), npy.getvalue())
    return buf.getvalue()


def unpack(data: bytes, fmt: str, version: int, *, max_bytes: int = MAX_BYTES) -> dict[str, Any]:
    """The tree :func:`pack` wrote as ``fmt``, checked; arrays are fresh writeable copies.

    Accepts versions up to ``version``; returns ``{"version": v, "data": tree}``.
    Raises TypeError when ``data`` is not bytes, ValueError for anything that is
    not such an archive (a pickle included: it is refused, never loaded).
    """
    if not isinstance(data, (bytes, bytearray, memoryview)):
        raise TypeError(f"data must be bytes, got {type(data).__name__}")
    data = bytes(data)
    what = f"an {fmt} archive"
    if data[:1] == b"\x80":
        raise ValueError(f"not {what}: the bytes look like a pickle, which is never loaded")
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as zf:
            members = {i.filename: i for i in zf.infolist()}
            total = sum(i.file_size for i in members.values())
            if total > max_bytes:
                raise ValueError(f"not {what}: it would inflate to {total} bytes (more than {max_bytes})")
            if _MANIFEST not in members:
                raise ValueError(f"not {what}: it has no {_MANIFEST}")
            manifest = json.loads(zf.read(_MANIFEST).decode("utf-8"), parse_constant=_no_constant)
            version_found = _check_manifest(manifest, fmt, version, what)
            specs = manifest["arrays"]
            expected = {_MANIFEST} | {k + ".npy" for k in specs}
            if set(members) != expected:
                extra = sorted(set(members) - expected)
                missing = sorted(expected - set(members))
                raise ValueError(f"not {what}: unexpected members {extra[:3]} or missing members {missing[:3]}")
            arrays = {k: _read_npy(zf.read(k + ".npy"), k, spec, what) for k, spec in specs.items()}
    except _READ_ERRORS as exc:
        if isinstance(exc, ValueError) and str(exc).startswith("not "):
            raise
        raise ValueError(f"not {what} (damaged or truncated): {type(exc).__name__}: {exc}") from None
    tree = _decode(manifest["data"], arrays, what)
    if not isinstance(tree, dict):
        raise ValueError(f"not {what}: its data is a {type(tree).__name__}, not a dict")
    return {"version": version_found, "data": tree}


def _member(name: str) -> zipfile.ZipInfo:
    info = zipfile.ZipInfo(name, date_time=_EPOCH)
    info.compress_type = zipfile.ZIP_DEFLATED
    info.external_attr = 0o644 << 16
    return info


def _no_constant(name: str) -> Any:
    raise ValueError(f"the manifest holds {name}, which is not a finite number")


def _encode(value: Any, arrays: dict[str, np.ndarray], where: str) -> Any:
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, int):
        return value
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"{where} is {value!r}: a non-finite number must be saved inside an array")
        return value
    if isinstance(value, np.ndarray):
        if value.dtype.kind not in _KINDS:
            raise ValueError(f"{where} is an array of dtype {value.dtype}: saves hold only bool, int and float arrays")
        name = f"a{len(arrays)}"
        arrays[name] = value
        return {_ARRAY: name}
    if isinstance(value, list):
        return [_encode(v, arrays, f"{where}[{i}]") for i, v in enumerate(value)]
    if isinstance(value, dict):
        out = {}
        for k, v in value.items():
            if not isinstance(k, str):
                raise TypeError(f"{where} has a key {k!r}: keys must be strings")
            out[k] = _encode(v, arrays, f"{where}[{k!r}]")
        if len(out) == 1 and _ARRAY in out:
            raise TypeError(f"{where} uses the reserved key {_ARRAY!r}")
        return out
    raise TypeError(f"{where} is a {type(value).__name__}: saves hold only plain data and numpy arrays")


def _decode(value: Any, arrays: dict[str, np.ndarray], what: str) -> Any:
    if isinstance(value, dict):
        if len(value) == 1 and _ARRAY in value:
            name = value[_ARRAY]
            if not isinstance(name, str) or name not in arrays:
                raise ValueError(f"not {what}: the manifest refers to an array {name!r} it does not list")
            return arrays[name]
        return {k: _decode(v, arrays, what) for k, v in value.items()}
    if isinstance(value, list):
        return [_decode(v, arrays, what) for v in value]
    return value


def _check_manifest(manifest: Any, fmt: str, version: int, what: str) -> int:
    if not isinstance(manifest, dict) or set(manifest) != {"format", "version", "arrays", "data"}:
        raise ValueError(f"not {what}: its manifest is not a dict of format, version, arrays and data")
    if manifest["format"] != fmt:
        raise ValueError(f"not {what}: its format is {manifest['format']!r}")
    v = manifest["version"]
    if isinstance(v, bool) or not isinstance(v, int) or v < 1:
        raise ValueError(f"not {what}: its version is {v!r}")
    if v > version:
        raise ValueError(f"{what} of version {v} is newer than this ecs-loco reads (up to version {version})")
    specs = manifest["arrays"]
    if not isinstance(specs, dict):
        raise ValueError(f"not {what}: its manifest's arrays are not a dict")
    for k, spec in specs.items():
        if not (isinstance(spec, dict) and set(spec) == {"dtype", "shape"} and isinstance(spec["dtype"], str)
                and isinstance(spec["shape"], list)
                and all(isinstance(n, int) and not isinstance(n, bool) and n >= 0 for n in spec["shape"])):
            raise ValueError(f"not {what}: array {k!r} has a bad description {spec!r}")
        if k == _MANIFEST[: -len(".json")] or "/" in k or not k.isidentifier():
            raise ValueError(f"not {what}: array name {k!r} is not allowed")
    return v


def _read_npy(raw: bytes, name: str, spec: dict, what: str) -> np.ndarray:
    fp = io.BytesIO(raw)
    major, _ = np.lib.format.read_magic(fp)
    if major == 1:
        shape, fortran, dtype = np.lib.format.read_array_header_1_0(fp)
    elif major in (2, 3):
        shape, fortran, dtype = np.lib.format.read_array_header_2_0(fp)
    else:
        raise ValueError(f"not {what}: array {name!r} has .npy format version {major}")
    if dtype.kind not in _KINDS or dtype.fields is not None or dtype.subdtype is not None:
        raise ValueError(f"not {what}: array {name!r} has dtype {dtype}, not bool, int or float")
    if dtype != np.dtype(spec["dtype"]) or list(shape) != spec["shape"]:
        raise ValueError(
            f"not {what}: array {name!r} is {dtype.str} {list(shape)}, its manifest says "
            f"{spec['dtype']} {spec['shape']}"
        )
    count = math.prod(shape)
    body = raw[fp.tell():]
    if len(body) != count * dtype.itemsize:
        raise ValueError(f"not {what}: array {name!r} holds {len(body)} bytes for {count} x {dtype.itemsize}")
    arr = np.frombuffer(body, dtype=dtype, count=count).reshape(shape, order="F" if fortran else "C")
    return np.array(arr, dtype=dtype.newbyteorder("="), order="C")
