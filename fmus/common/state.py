"""Saved FMU state of the stepped slaves: what a component saves, and the byte format.

A component lists its mutable state once, in a :class:`StateFields` (the ``state_fields``
of the stepper contract, :mod:`drillcosim.fmus.common.fmi`): arrays, saved as copies and
restored in place (the kernels keep their buffers and the argument tuples bound to
them), scalar attributes, restored by assignment, and parts with a state of their own
size (the live window of a ring buffer).  Work space written before it is read in every
step and constants are not listed.

Serialized, a state is (all integers little-endian):

    MAGIC (21 bytes) | FORMAT_VERSION (uint32) | header length n (uint32) |
    header: n bytes of UTF-8 JSON | the arrays' bytes, one after the other

The header holds the FMU's model name, the instance's structure (its fingerprint:
the variables, the state arrays' dtypes and shapes, the attributes' and parts' names,
facts such as the model choice) and the saved values, each array replaced by
``{"__ndarray__": [dtype, shape]}`` in the order its bytes follow.  Floats are written
with ``repr`` (JSON of Python), so every value comes back to the bit.
"""
from __future__ import annotations

import json
import struct
from typing import Any

import numpy as np

MAGIC = b"drillcosim FMU state\n"
FORMAT_VERSION = 1
_ARRAY = "__ndarray__"
_PREFIX = struct.Struct("<II")   # format version, header length


class StateFormatError(ValueError):
    """Bytes that are not a serialized state this code can read; the message says why."""


class StateFields:
    """The mutable state of a component, listed in one place (see the module doc).

    ``arrays``: name -> live array; ``attributes``: name -> (owner, attribute name) of a
    Python scalar; ``parts``: name -> object with ``save() -> dict``, ``restore(dict)``
    (which checks what it is given before it changes anything) and a JSON-able
    ``structure``; ``facts``: JSON-able values the instance's structure also depends on
    (e.g. the model).  ``structure`` is the fingerprint a restored state must share.
    """

    def __init__(self, arrays: dict | None = None, attributes: dict | None = None,
                 parts: dict | None = None, facts: dict | None = None):
        arrays, attributes, parts = dict(arrays or {}), dict(attributes or {}), dict(parts or {})
        names = [*arrays, *attributes, *parts]
        if len(set(names)) != len(names):
            raise ValueError(f"StateFields: a name is listed twice in {names}")
        self._arrays = tuple(arrays.items())
        self._attributes = tuple(attributes.items())
        self._parts = tuple(parts.items())
        self.structure = {
            "arrays": {name: [a.dtype.str, list(a.shape)] for name, a in self._arrays},
            "attributes": sorted(attributes),
            "parts": {name: part.structure for name, part in self._parts},
            "facts": dict(facts or {}),
        }

    def save(self) -> dict:
        """Copies of the arrays, the attributes' values and the parts' saves, by name."""
        saved = {name: a.copy() for name, a in self._arrays}
        for name, (owner, attr) in self._attributes:
            saved[name] = getattr(owner, attr)
        for name, part in self._parts:
            saved[name] = part.save()
        return saved

    def restore(self, saved: dict) -> None:
        """Copy a save of an instance of the same structure back, arrays in place; the
        parts first, so that one refusing its save leaves everything unchanged."""
        for name, part in self._parts:
            part.restore(saved[name])
        for name, a in self._arrays:
            np.copyto(a, saved[name])
        for name, (owner, attr) in self._attributes:
            setattr(owner, attr, saved[name])


def _check_component(structure: dict, saved: dict) -> None:
    """Raise StateFormatError unless ``saved`` has the names of ``structure`` (a
    :attr:`StateFields.structure`) and its arrays their dtypes and shapes."""
    expected = {*structure["arrays"], *structure["attributes"], *structure["parts"]}
    if set(saved) != expected:
        raise StateFormatError(f"the component's entries {sorted(saved)} differ from its "
                               f"structure's {sorted(expected)}")
    for name, (dtype, shape) in structure["arrays"].items():
        a = saved[name]
        if not isinstance(a, np.ndarray) or a.dtype.str != dtype or list(a.shape) != shape:
            raise StateFormatError(f"array {name} is {_describe(a)}, its structure says "
                                   f"{dtype} of shape {tuple(shape)}")


def _describe(value) -> str:
    """An array's dtype and shape, or a value's repr, for messages."""
    if isinstance(value, np.ndarray):
        return f"{value.dtype.str} of shape {value.shape}"
    return repr(value)


def differences(saved: Any, here: Any, path: str = "") -> list[str]:
    """The paths where two structures differ, each with both values (for messages)."""
    if isinstance(saved, dict) and isinstance(here, dict):
        out = []
        for key in sorted({*saved, *here}, key=str):
            where = f"{path}.{key}" if path else str(key)
            if key not in here:
                out.append(f"{where} only in the saved state")
            elif key not in saved:
                out.append(f"{where} missing from the saved state")
            else:
                out += differences(saved[key], here[key], where)
        return out
    return [] if saved == here else [f"{path or 'structure'} = {saved!r} in the saved state, "
                                     f"{here!r} here"]


def pack(header: dict, values: dict) -> bytes:
    """Serialize ``values`` (nested dicts of arrays and JSON scalars) after ``header``."""
    arrays: list[np.ndarray] = []
    text = json.dumps({**header, "values": _encode(values, arrays)}, default=_scalar)
    head = text.encode("utf-8")
    return b"".join([MAGIC, _PREFIX.pack(FORMAT_VERSION, len(head)), head,
                     *(np.ascontiguousarray(a).tobytes() for a in arrays)])


def unpack(data: bytes) -> tuple[dict, dict]:
    """(header, values) of :func:`pack`; the arrays are read-only views of ``data``.
    Raises StateFormatError naming what is wrong."""
    data = bytes(data)
    if not data.startswith(MAGIC):
        raise StateFormatError(f"it does not start with {MAGIC!r} (got {data[:len(MAGIC)]!r})")
    start = len(MAGIC) + _PREFIX.size
    if len(data) < start:
        raise StateFormatError(f"{len(data)} bytes end inside the prefix")
    version, n = _PREFIX.unpack_from(data, len(MAGIC))
    if version != FORMAT_VERSION:
        raise StateFormatError(f"format version {version}; this FMU reads version "
                               f"{FORMAT_VERSION}")
    try:
        header = json.loads(data[start:start + n].decode("utf-8"))
        values = header.pop("values")
    except (UnicodeDecodeError, ValueError, KeyError, AttributeError, TypeError) as exc:
        raise StateFormatError(f"the header is not readable ({exc})") from None
    offset = [start + n]
    values = _decode(values, data, offset)
    if offset[0] != len(data):
        raise StateFormatError(f"{len(data) - offset[0]} bytes after the last array")
    return header, values


def _encode(value, arrays: list):
    if isinstance(value, np.ndarray):
        arrays.append(value)
        return {_ARRAY: [value.dtype.str, list(value.shape)]}
    if isinstance(value, dict):
        return {key: _encode(v, arrays) for key, v in value.items()}
    return value


def _scalar(value):
    if isinstance(value, np.generic):   # numpy scalars JSON cannot write (int64, bool_)
        return value.item()
    raise TypeError(f"a saved state cannot hold {value!r}")


def _decode(value, data: bytes, offset: list):
    if isinstance(value, dict) and set(value) == {_ARRAY}:
        try:
            dtype, shape = np.dtype(value[_ARRAY][0]), tuple(int(s) for s in value[_ARRAY][1])
        except (TypeError, ValueError, IndexError) as exc:
            raise StateFormatError(f"array descriptor {value!r} is not readable ({exc})") from None
        count = int(np.prod(shape)) if min(shape, default=0) >= 0 else -1
        end = offset[0] + count * dtype.itemsize
        if dtype.hasobject or count < 0 or end > len(data):
            raise StateFormatError(f"array {dtype.str} of shape {shape} does not fit the "
                                   f"{len(data)} bytes")
        a = np.frombuffer(data, dtype, count, offset[0]).reshape(shape)
        offset[0] = end
        return a
    if isinstance(value, dict):
        return {key: _decode(v, data, offset) for key, v in value.items()}
    return value


def fingerprint(structure: dict) -> str:
    """The canonical text of a structure: two instances fit when theirs are equal."""
    return json.dumps(structure, sort_keys=True)


class SavedState:
    """An FMU state: the slave's FMI-layer values ``fmi`` and its component's save
    ``component`` (None when saved before exitInitializationMode), with the FMU's model
    name and the saving instance's structure.  ``owner`` (a weak reference, None after
    deserialization) is the instance whose log names a refused use of the state.  Never
    changed once made (so its bytes are made once)."""

    __slots__ = ("owner", "model", "structure", "fingerprint", "fmi", "component", "_bytes")

    def __init__(self, owner, model: str, structure: dict, fingerprint_: str, fmi: dict,
                 component: dict | None):
        self.owner, self.model, self.structure = owner, model, structure
        self.fingerprint, self.fmi, self.component = fingerprint_, fmi, component
        self._bytes = None

    def to_bytes(self) -> bytes:
        """The serialized state (module doc)."""
        if self._bytes is None:
            self._bytes = pack({"model": self.model, "structure": self.structure},
                                   {"fmi": self.fmi, "component": self.component})
        return self._bytes

    @classmethod
    def from_bytes(cls, data: bytes) -> "SavedState":
        """The state serialized in ``data``; StateFormatError if the bytes are not one or
        its component's entries do not match the structure it names."""
        header, values = unpack(data)
        try:
            model, structure = str(header["model"]), header["structure"]
            fmi, component, fields = values["fmi"], values["component"], structure["component"]
            if not isinstance(fmi, dict) or (component is None) != (fields is None):
                raise StateFormatError("the FMI-layer values or the component's are malformed")
            if component is not None:
                _check_component(fields, component)
        except (KeyError, TypeError, AttributeError) as exc:
            raise StateFormatError(f"an entry is missing or malformed ({exc!r})") from None
        state = cls(None, model, structure, fingerprint(structure), fmi, component)
        state._bytes = bytes(data)
        return state
