"""The byte format of saved FMU states (drillcosim.fmus.common.state): values come back to
the bit, damaged bytes are refused naming what is wrong."""
import math
import struct

import numpy as np
import pytest

from drillcosim.fmus.common.state import (FORMAT_VERSION, MAGIC, StateFields, StateFormatError,
                                          pack, unpack)


def test_pack_and_unpack_return_every_value_to_the_bit():
    values = {"a": np.array([math.nan, -0.0, 5e-324, 1.7976931348623157e308, 0.1 + 0.2]),
              "idx": np.array([[1, -2], [3, 2 ** 62]], dtype=np.int64), "empty": np.empty(0),
              "t": 0.1 + 0.2, "zero": -0.0, "tiny": 5e-324, "nan": math.nan, "n": np.int64(7),
              "flag": True, "text": "100% of 'it'", "none": None, "nested": {"b": np.arange(3.0)}}
    header, back = unpack(pack({"model": "M"}, values))
    assert header == {"model": "M"}
    assert back.keys() == values.keys() and back["nested"].keys() == {"b"}
    for key in ("a", "idx", "empty"):
        a, b = values[key], back[key]
        assert (a.dtype, a.shape, a.tobytes()) == (b.dtype, b.shape, b.tobytes()), key
    assert back["nested"]["b"].tobytes() == values["nested"]["b"].tobytes()
    for key in ("t", "zero", "tiny", "nan"):
        assert struct.pack("<d", back[key]) == struct.pack("<d", values[key]), key
    assert (back["n"], back["flag"], back["text"], back["none"]) == (7, True, "100% of 'it'", None)


@pytest.mark.parametrize("damage, match", [
    (lambda b: b[:10], "does not start with"),
    (lambda b: b[:len(MAGIC) + 3], "inside the prefix"),
    (lambda b: b[:len(MAGIC)] + struct.pack("<I", FORMAT_VERSION + 1) + b[len(MAGIC) + 4:],
     "format version"),
    (lambda b: b[:len(MAGIC) + 8] + b"[" + b[len(MAGIC) + 9:], "header is not readable"),
    (lambda b: b[:-1], "does not fit"),
    (lambda b: b + b"\0", "bytes after the last array"),
])
def test_damaged_bytes_are_refused_naming_the_damage(damage, match):
    data = pack({"model": "M"}, {"a": np.arange(4.0)})
    with pytest.raises(StateFormatError, match=match):
        unpack(damage(data))


def test_state_fields_restore_arrays_in_place_and_refuse_a_name_twice():
    class Owner:
        k = 3
    owner, a = Owner(), np.arange(3.0)
    fields = StateFields(arrays={"a": a}, attributes={"k": (owner, "k")}, facts={"model": "X"})
    assert fields.structure == {"arrays": {"a": ["<f8", [3]]}, "attributes": ["k"],
                                "parts": {}, "facts": {"model": "X"}}
    saved = fields.save()
    a[:], owner.k = -1.0, 9
    fields.restore(saved)
    assert a.tolist() == [0.0, 1.0, 2.0] and owner.k == 3
    saved["a"][0] = 5.0   # the save is a copy, the array the same object
    assert a[0] == 0.0 and fields._arrays[0][1] is a
    with pytest.raises(ValueError, match="listed twice"):
        StateFields(arrays={"a": a}, attributes={"a": (owner, "k")})
