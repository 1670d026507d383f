"""A glTF file's bytes into its JSON document and binary chunk: the .glb container and the JSON, checked.

The first step of reading (:func:`read_container`); the document's fields are
checked next by :func:`ecs_loco.gltf.validate.check_document`.
"""

from __future__ import annotations

import json
import struct

from ecs_loco.gltf.fields import _fail

__all__ = ["read_container"]

_JSON_CHUNK = 0x4E4F534A
_BIN_CHUNK = 0x004E4942


def _no_constants(name: str):
    raise ValueError(f"{name} is not a JSON number")


def read_container(data: bytes, where: str) -> tuple[dict, bytes | None]:
    """The JSON document and the binary chunk (None for a .gltf or a .glb without one) of a file's bytes.

    ``where`` names the file in messages. Raises ValueError for a .glb whose
    header or chunks do not add up, for JSON that does not parse (with the
    line and column), and for a document that is not a JSON object.
    """
    blob = None
    if data[:4] == b"glTF":
        if len(data) < 20:
            raise _fail(where, "", f"not a readable glTF file: the .glb header needs 20 bytes, the file has "
                                   f"{len(data)}")
        _, version, length = struct.unpack_from("<III", data, 0)
        if version != 2:
            raise _fail(where, "", f"not a readable glTF file: .glb container version {version} (need 2)")
        if length != len(data):
            raise _fail(where, "", f"not a readable glTF file: the .glb header says {length} bytes, the file has "
                                   f"{len(data)}")
        chunks = []
        at = 12
        while at < len(data):
            if at + 8 > len(data):
                raise _fail(where, "", f"not a readable glTF file: chunk header at byte {at} is cut short")
            size, kind = struct.unpack_from("<II", data, at)
            if at + 8 + size > len(data):
                raise _fail(where, "", f"not a readable glTF file: chunk at byte {at} says {size} bytes, "
                                       f"only {len(data) - at - 8} follow")
            chunks.append((kind, data[at + 8 : at + 8 + size]))
            at += 8 + size
        if not chunks or chunks[0][0] != _JSON_CHUNK:
            raise _fail(where, "", "not a readable glTF file: the first .glb chunk is not JSON")
        text = chunks[0][1]
        if len(chunks) > 1 and chunks[1][0] == _BIN_CHUNK:
            blob = chunks[1][1]
    else:
        text = data
    try:
        doc = json.loads(text.decode("utf-8"), parse_constant=_no_constants)
    except UnicodeDecodeError as e:
        raise _fail(where, "", f"not a readable glTF file: the JSON is not UTF-8 (byte {e.start})") from None
    except json.JSONDecodeError as e:
        raise _fail(where, "", f"not a readable glTF file: broken JSON at line {e.lineno} column {e.colno} "
                               f"({e.msg})") from None
    except ValueError as e:  # a NaN or Infinity literal, or an integer of thousands of digits
        raise _fail(where, "", f"not a readable glTF file: {e}") from None
    except RecursionError:
        raise _fail(where, "", "not a readable glTF file: JSON nested too deep") from None
    if not isinstance(doc, dict):
        raise _fail(where, "", f"not a readable glTF file: the JSON is a {type(doc).__name__}, not an object")
    return doc, blob
