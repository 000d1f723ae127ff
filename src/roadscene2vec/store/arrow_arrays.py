"""numpy <-> Arrow arrays through their buffers, for the store's hot paths.

Why not ``pa.array`` / ``Array.to_numpy``: every call to those goes through pyarrow's pandas shim,
which imports pandas on first use (about 0.4 s on a quiet machine, more than a whole first ingest
of 100 clips should take), and each call costs tens of microseconds of Python checks. Building
arrays from buffers (``Array.from_buffers``) and reading buffers back with ``np.frombuffer``
gives the same arrays (same types, values and nulls; tested against ``pa.array``) without either.

Only the types the store writes are handled: ``bool``, ``int8``, ``int32``, ``int64``,
``float32``, ``float64``, ``string`` and ``dictionary<int32, string>``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pyarrow as pa

from roadscene2vec.errors import ValidationError
from roadscene2vec.util.codes import StringCodes, first_seen_codes

_NUMPY = {pa.int8(): np.int8, pa.int32(): np.int32, pa.int64(): np.int64, pa.float32(): np.float32,
          pa.float64(): np.float64}  # fmt: skip
#: Most bytes of one string array (Arrow ``string`` has int32 offsets).
MAX_STRING_BYTES = 2**31 - 1


def _bits(values: np.ndarray) -> pa.Buffer:
    """Arrow bitmap (least significant bit first) of a bool array."""
    return pa.py_buffer(np.packbits(np.asarray(values, dtype=bool), bitorder="little"))


def _validity(null: np.ndarray | None, n: int) -> tuple[pa.Buffer | None, int]:
    """(validity bitmap or ``None`` when nothing is null, null count) of a bool ``[n]`` null mask."""
    if null is None:
        return None, 0
    null = np.asarray(null, dtype=bool)
    if null.shape != (n,):
        raise ValidationError(f"null mask: expected shape ({n},), found {null.shape}")
    nulls = int(np.count_nonzero(null))
    return (None, 0) if nulls == 0 else (_bits(~null), nulls)


def numeric(values: np.ndarray, type: pa.DataType, null: np.ndarray | None = None) -> pa.Array:
    """A numeric or bool Arrow array of the 1-D ``values`` (cast to ``type``), null where ``null``.

    Values are cast with numpy's ``astype`` rules (as ``pa.array`` does for numpy input of the
    same dtype); callers pass arrays already of the target dtype, or integers known to fit.
    """
    values = np.asarray(values).reshape(-1)
    n = values.shape[0]
    validity, nulls = _validity(null, n)
    if type == pa.bool_():
        data = _bits(values)
    else:
        data = pa.py_buffer(np.ascontiguousarray(values, dtype=_NUMPY[type]))
    return pa.Array.from_buffers(type, n, [validity, data], null_count=nulls)


def checked_int32(values: np.ndarray, what: str) -> np.ndarray:
    """``values`` as int32, refusing values outside int32 (``OverflowError`` naming ``what``)."""
    values = np.asarray(values)
    if values.size and values.dtype != np.int32 and (values.min() < -(2**31) or values.max() > 2**31 - 1):
        raise OverflowError(f"{what}: value outside int32 [{values.min()}, {values.max()}]")
    return values.astype(np.int32)


def strings(values: Sequence[str], null: np.ndarray | None = None) -> pa.Array:
    """An Arrow ``string`` array of ``values`` (``UnicodeEncodeError`` on text UTF-8 cannot hold).

    Null entries (``null`` true) are written as empty strings under the validity bitmap.
    """
    n = len(values)
    validity, nulls = _validity(null, n)
    if nulls:
        assert null is not None  # nulls > 0 only with a mask
        values = ["" if gone else v for v, gone in zip(values, null.tolist(), strict=True)]
    encoded = [v.encode("utf-8") for v in values]  # a non-str value fails here, as in pa.array
    lengths = np.fromiter(map(len, encoded), dtype=np.int64, count=n)
    offsets = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(lengths, out=offsets[1:])
    if offsets[-1] > MAX_STRING_BYTES:
        raise OverflowError(f"string column of {int(offsets[-1]):,} bytes: more than an Arrow string array holds")
    data = pa.py_buffer(b"".join(encoded))
    return pa.Array.from_buffers(pa.string(), n, [validity, pa.py_buffer(offsets.astype(np.int32)), data], null_count=nulls)


def dictionary(codes: np.ndarray, vocabulary: Sequence[str]) -> pa.DictionaryArray:
    """``dictionary<int32, string>`` of int codes into ``vocabulary`` (codes are not range-checked here)."""
    return pa.DictionaryArray.from_arrays(numeric(checked_int32(codes, "dictionary code"), pa.int32()),
                                          strings(list(vocabulary)))  # fmt: skip


def encode_strings(values: Sequence[str] | np.ndarray) -> pa.DictionaryArray:
    """Dictionary-encode strings; the dictionary lists each value once, in order of first appearance.

    The same array as ``pa.array(list(values), pa.string()).dictionary_encode()``.
    """
    codes, distinct = first_seen_codes(values)
    return pa.DictionaryArray.from_arrays(numeric(codes.astype(np.int32), pa.int32()), strings(distinct))


# -- Arrow -> numpy ---------------------------------------------------------------------------


def one_chunk(array: pa.Array | pa.ChunkedArray) -> pa.Array:
    """One array of a column (``concat_arrays``: ``combine_chunks`` of a dictionary column imports pandas)."""
    if not isinstance(array, pa.ChunkedArray):
        return array
    if array.num_chunks == 1:
        return array.chunk(0)
    if array.num_chunks == 0:
        return pa.nulls(0, array.type)
    return pa.concat_arrays(array.chunks)


def null_mask(array: pa.Array | pa.ChunkedArray) -> np.ndarray:
    """bool ``[n]``: which entries are null."""
    array = one_chunk(array)
    n = len(array)
    if array.null_count == 0:
        return np.zeros(n, dtype=bool)
    bitmap = array.buffers()[0]
    valid = np.unpackbits(np.frombuffer(bitmap, dtype=np.uint8), bitorder="little", count=array.offset + n)
    return ~valid[array.offset :].astype(bool)


def to_numpy(array: pa.Array | pa.ChunkedArray) -> np.ndarray:
    """The values of a numeric or bool array (whatever lies under nulls: combine with :func:`null_mask`)."""
    array = one_chunk(array)
    n, offset = len(array), array.offset
    data = array.buffers()[1]
    if array.type == pa.bool_():
        if data is None:
            return np.zeros(n, dtype=bool)
        bits = np.unpackbits(np.frombuffer(data, dtype=np.uint8), bitorder="little", count=offset + n)
        return bits[offset:].astype(bool)
    dtype = np.dtype(_NUMPY[array.type])
    if data is None:
        return np.zeros(n, dtype=dtype)
    return np.frombuffer(data, dtype=dtype, count=offset + n)[offset:]


def identical_tables(a: pa.Table, b: pa.Table) -> bool:
    """Whether two tables hold the same columns, types and values bit for bit (schema metadata aside).

    Stricter than ``Table.equals`` where that one is loose: ``-0.0`` and ``0.0`` differ here, and
    dictionary columns must share their dictionary and codes (the same strings coded otherwise
    differ). NaN equals a NaN of the same bits, where ``Table.equals`` says no. A floating-point
    column with nulls is never called identical (its values under the nulls are not compared;
    the store writes none).
    """
    if a.num_rows != b.num_rows or not a.schema.remove_metadata().equals(b.schema.remove_metadata()):
        return False
    return all(_identical(one_chunk(x), one_chunk(y)) for x, y in zip(a.columns, b.columns, strict=True))


def _identical(x: pa.Array, y: pa.Array) -> bool:
    if isinstance(x, pa.DictionaryArray):
        return (x.null_count == y.null_count == 0 and x.dictionary.equals(y.dictionary)
                and _identical(x.indices, y.indices))  # fmt: skip
    if x.null_count or y.null_count:
        return not pa.types.is_floating(x.type) and x.equals(y)
    if x.type == pa.bool_() or x.type in _NUMPY:
        bits_x, bits_y = np.ascontiguousarray(to_numpy(x)), np.ascontiguousarray(to_numpy(y))
        return np.array_equal(bits_x.view(np.uint8), bits_y.view(np.uint8))
    return x.equals(y)  # strings: compared exactly


def coded_strings(array: pa.Array | pa.ChunkedArray) -> StringCodes | None:
    """The strings of a dictionary array with their codes (``None`` for other arrays).

    Raises:
        ValueError: A null, or a code outside the dictionary.
    """
    array = one_chunk(array)
    if not isinstance(array, pa.DictionaryArray):
        return None
    if array.null_count:
        raise ValueError("null in a string column")
    if array.dictionary.null_count:
        raise ValueError("null in a string column's dictionary")
    try:
        return StringCodes.build(to_numpy(array.indices), array.dictionary.to_pylist())
    except ValueError:
        raise ValueError("dictionary code outside its dictionary") from None


def decode_strings(array: pa.Array | pa.ChunkedArray) -> np.ndarray:
    """object ``[n]`` strings of a ``string`` or dictionary array (``ValueError`` on a null)."""
    array = one_chunk(array)
    if array.null_count:
        raise ValueError("null in a string column")
    if isinstance(array, pa.DictionaryArray):
        values = np.empty(len(array.dictionary), dtype=object)
        values[:] = array.dictionary.to_pylist()
        codes = to_numpy(array.indices).astype(np.int64)
        if codes.size and (codes.min() < 0 or codes.max() >= values.shape[0]):
            raise ValueError("dictionary code outside its dictionary")
        return values[codes]
    out = np.empty(len(array), dtype=object)
    out[:] = array.to_pylist()
    return out
