"""The weight file's byte layout, parsed from include/fusion/model/weight_layout.def: the one
description the C++ reader and writer include as X-macros. Used by tools/export_weights.py (writing)
and tools/check_weight_file.py (reading). Standard library only.

    HEADER["laser_length"]   Field(offset=52, type="u32", count=1)
    ENTRY["dims"]            Field(offset=64, type="u32", count=4)   (offset within an entry)
    CONSTANTS["header_bytes"] 512

    pack(buf, HEADER["camera_mean"], (0.485, 0.456, 0.406))    values at the field, little-endian
    unpack(buf, HEADER["laser_convs"]) -> 30 ints;  unpack(buf, ENTRY["offset"], base=512) -> int
    reserved_ranges() -> [(140, 144), (488, 512)]   header bytes no field covers (must be zero)
"""
import os
import re
import struct
from typing import NamedTuple

DEF_PATH = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "include", "fusion",
                        "model", "weight_layout.def")
_CODES = {"char": "s", "u32": "I", "u64": "Q", "f32": "f", "f64": "d"}
_SIZES = {"char": 1, "u32": 4, "u64": 8, "f32": 4, "f64": 8}


class Field(NamedTuple):
    offset: int
    type: str
    count: int

    @property
    def size(self) -> int:
        return _SIZES[self.type] * self.count

    @property
    def end(self) -> int:
        return self.offset + self.size

    @property
    def format(self) -> str:
        return f"<{self.count}s" if self.type == "char" else f"<{self.count}{_CODES[self.type]}"


def _parse(path: str):
    header, entry, constants = {}, {}, {}
    item = re.compile(r"^FUSION_WEIGHT_(HEADER|ENTRY|CONSTANT)\((.*)\)\s*$")
    with open(path) as fh:
        for number, line in enumerate(fh, 1):
            line = line.strip()
            if not line or line.startswith("//"):
                continue
            m = item.match(line)
            if not m:
                raise ValueError(f"{path}: line {number}: expected FUSION_WEIGHT_HEADER/ENTRY/CONSTANT(...), "
                                 f"found {line[:60]!r}")
            args = [a.strip() for a in m.group(2).split(",")]
            if m.group(1) == "CONSTANT":
                constants[args[0]] = int(args[1])
                continue
            name, offset, typ, count = args
            if typ not in _CODES:
                raise ValueError(f"{path}: line {number}: type: expected one of {sorted(_CODES)}, found {typ!r}")
            (header if m.group(1) == "HEADER" else entry)[name] = Field(int(offset), typ, int(count))
    return header, entry, constants


HEADER, ENTRY, CONSTANTS = _parse(DEF_PATH)


def pack(buf: bytearray, field: Field, values, base: int = 0) -> None:
    """Write `values` (one value, a sequence of `count`, or bytes for char) at base + field.offset."""
    if field.type == "char":
        struct.pack_into(field.format, buf, base + field.offset, values)
        return
    if not isinstance(values, (list, tuple)):
        values = (values,)
    struct.pack_into(field.format, buf, base + field.offset, *values)


def unpack(buf, field: Field, base: int = 0):
    """The field's value (count 1), its values (a tuple), or its bytes (char)."""
    v = struct.unpack_from(field.format, buf, base + field.offset)
    return v[0] if field.count == 1 or field.type == "char" else v


def reserved_ranges():
    """[(lo, hi)] of header bytes that no field covers."""
    out, at = [], 0
    for f in sorted(HEADER.values()):
        if f.offset > at:
            out.append((at, f.offset))
        at = max(at, f.end)
    if at < CONSTANTS["header_bytes"]:
        out.append((at, CONSTANTS["header_bytes"]))
    return out
