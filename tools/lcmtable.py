"""LCM messages of one fixed-size type as a numpy structured array, decoded in one call.

The per-message decode of lcm-gen's Python is a few struct.unpack calls per field: 0.4 s for
the 26 000 messages of one paper run, most of a campaign run's analysis. A type without strings
or variable-length arrays has one byte layout, so numpy reads all its messages at once with a
big-endian dtype built from the reflection lcm-gen (>= 1.5) writes into each class
(__slots__, __typenames__, __dimensions__). The fingerprint and the length of every message
are checked: a message that is not of the type is refused, as the generated decode refuses it.

    dtype_of(cls)            the dtype, or None when the type has a variable size
    Table(cls)               a channel's messages: .append(bytes), len(), iteration and [i]
                             give the generated objects (decoded on first use), .array the
                             structured array (native byte order)
"""
import importlib

import numpy as np

_PRIMITIVE = {"int8_t": ">i1", "int16_t": ">i2", "int32_t": ">i4", "int64_t": ">i8", "float": ">f4",
              "double": ">f8", "byte": "u1", "boolean": "i1"}


def _resolve(typename: str):
    package, _, name = typename.rpartition(".")
    return getattr(importlib.import_module(package), name)


def dtype_of(cls):
    """The big-endian dtype of an encoded message of cls after its 8-byte fingerprint (nested
    types are encoded inline without one), or None for a type of variable size."""
    try:
        names, types, dims = cls.__slots__, cls.__typenames__, cls.__dimensions__
    except AttributeError:
        raise RuntimeError(f"lcmtable: {cls.__name__} was generated without reflection (lcm-gen < 1.5): "
                           "run tools/bootstrap and rebuild, so that the build uses .venv's lcm-gen") from None
    fields = []
    for name, typename, dim in zip(names, types, dims):
        if typename == "string" or (dim and not all(isinstance(d, int) for d in dim)):
            return None
        base = _PRIMITIVE.get(typename)
        if base is None:
            base = dtype_of(_resolve(typename))
            if base is None:
                return None
        fields.append((name, base, tuple(dim)) if dim else (name, base))
    return np.dtype(fields)


class Table:
    """The messages of one channel, of one fixed-size type, in the order appended."""

    def __init__(self, cls):
        self.cls = cls
        self.dtype = dtype_of(cls)
        if self.dtype is None:
            raise ValueError(f"lcmtable: {cls.__name__} has a variable size")
        self._fingerprint = cls._get_packed_fingerprint()
        self._size = 8 + self.dtype.itemsize
        self._raw = []
        self._array = None
        self._objects = None

    def append(self, data: bytes) -> None:
        if len(data) != self._size or data[:8] != self._fingerprint:
            raise ValueError(f"lcmtable: a message of {len(data)} bytes is not a {self.cls.__name__} "
                             f"({self._size} bytes, fingerprint {self._fingerprint.hex()})")
        self._raw.append(bytes(data))
        self._array = self._objects = None

    def reorder(self, order) -> None:
        """Puts the messages in the given order (indices into the current one)."""
        self._raw = [self._raw[i] for i in order]
        self._array = self._objects = None

    @property
    def array(self) -> np.ndarray:
        if self._array is None:
            big = np.frombuffer(b"".join(self._raw), dtype=np.dtype([("fp", "V8"), ("m", self.dtype)]))["m"]
            self._array = big.astype(self.dtype.newbyteorder("="))
        return self._array

    def _decoded(self) -> list:
        if self._objects is None:
            self._objects = [self.cls.decode(d) for d in self._raw]
        return self._objects

    def __len__(self) -> int:
        return len(self._raw)

    def __iter__(self):
        return iter(self._decoded())

    def __getitem__(self, i):
        return self._decoded()[i]
