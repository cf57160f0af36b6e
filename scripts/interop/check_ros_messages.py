#!/usr/bin/env python3
"""Check appeal-ros's CDR bytes and ros2msg definitions against rosbags.

Reads the JSON file the Rust test wrote: a list of samples, each with the ROS type name, the
message encoded by Rust (little and big endian, hex), the field values Rust says it encoded, and
Rust's definition text. For the ROS2_HUMBLE and ROS2_JAZZY typestores of rosbags it checks:

  (a) rosbags decodes Rust's bytes (both byte orders) to exactly those field values;
  (b) rosbags encodes those field values to exactly Rust's bytes;
  (c) Rust's definition equals rosbags' generate_msgdef(type, ros_version=2). Rust follows
      Jazzy; Humble's Marker lacks the constant ARROW_STRIP=12 (added in Iron), which is the one
      difference allowed, and only for the Humble store. Constants are not on the wire.

Non-finite floats travel as the strings "inf", "-inf", "nan" (JSON has no literal for them).
Prints one line per failure and a closing 'N passed, N failed' line; exits 1 on any failure.
"""

import json
import math
import sys

import numpy as np
from rosbags.interfaces import Nodetype
from rosbags.typesys import Stores, get_typestore

NUMPY = {
    'bool': np.bool_, 'byte': np.uint8, 'char': np.uint8, 'octet': np.uint8,
    'int8': np.int8, 'uint8': np.uint8, 'int16': np.int16, 'uint16': np.uint16,
    'int32': np.int32, 'uint32': np.uint32, 'int64': np.int64, 'uint64': np.uint64,
    'float32': np.float32, 'float64': np.float64,
}


def as_float(v):
    if isinstance(v, str):
        return {'inf': math.inf, '-inf': -math.inf, 'nan': math.nan}[v]
    return float(v)


def build_base(name, v):
    if name == 'string':
        if not isinstance(v, str):
            raise TypeError(f'expected a string, got {v!r}')
        return v
    if name == 'bool':
        if not isinstance(v, bool):
            raise TypeError(f'expected a bool, got {v!r}')
        return v
    if name in ('float32', 'float64'):
        # Through numpy so that a float32 field holds the exact float32 value.
        return float(NUMPY[name](as_float(v)))
    return int(v)


def build(ts, typename, value):
    """A rosbags message object of `typename` from the JSON values."""
    _, fields = ts.fielddefs[typename]
    if set(value) != {name for name, _ in fields}:
        raise ValueError(f'{typename}: Rust fields {sorted(value)} != rosbags fields '
                         f'{[n for n, _ in fields]}')
    kwargs = {name: build_field(ts, desc, value[name]) for name, desc in fields}
    return ts.types[typename](**kwargs)


def build_field(ts, desc, v):
    kind, rest = desc
    if kind == Nodetype.BASE:
        return build_base(rest[0], v)
    if kind == Nodetype.NAME:
        return build(ts, rest, v)
    (subkind, subrest), length = rest
    if kind == Nodetype.ARRAY and len(v) != length:
        raise ValueError(f'array of {len(v)} elements, the type has {length}')
    if subkind == Nodetype.BASE and subrest[0] != 'string':
        name = subrest[0]
        conv = as_float if name.startswith('float') else (bool if name == 'bool' else int)
        return np.array([conv(x) for x in v], dtype=NUMPY[name])
    return [build_field(ts, (subkind, subrest), x) for x in v]


def same(a, b):
    if isinstance(a, float) or isinstance(b, float):
        return (math.isnan(a) and math.isnan(b)) or a == b
    return a == b


def compare(ts, typename, got, want, path, errors):
    _, fields = ts.fielddefs[typename]
    for name, desc in fields:
        compare_field(ts, desc, getattr(got, name), getattr(want, name), f'{path}.{name}', errors)


def compare_field(ts, desc, got, want, path, errors):
    kind, rest = desc
    if kind == Nodetype.BASE:
        if type(got) is not type(want) and not (isinstance(got, (int, float)) and
                                                isinstance(want, (int, float))):
            errors.append(f'{path}: type {type(got).__name__} != {type(want).__name__}')
        elif not same(got, want):
            errors.append(f'{path}: decoded {got!r}, Rust says {want!r}')
        return
    if kind == Nodetype.NAME:
        compare(ts, rest, got, want, path, errors)
        return
    (subkind, subrest), _ = rest
    if len(got) != len(want):
        errors.append(f'{path}: decoded {len(got)} elements, Rust says {len(want)}')
        return
    if isinstance(want, np.ndarray):
        if got.dtype != want.dtype:
            errors.append(f'{path}: dtype {got.dtype} != {want.dtype}')
        elif not np.array_equal(got, want, equal_nan=want.dtype.kind == 'f'):
            errors.append(f'{path}: decoded {got!r}, Rust says {want!r}')
        return
    for i, (g, w) in enumerate(zip(got, want)):
        compare_field(ts, (subkind, subrest), g, w, f'{path}[{i}]', errors)


# Lines of Rust's (Jazzy) definitions that a store's definitions do not have.
MISSING_IN_STORE = {Stores.ROS2_HUMBLE: ['int32 ARROW_STRIP=12\n'], Stores.ROS2_JAZZY: []}


def check_sample(ts, store, sample):
    typename = sample['type']
    errors = []
    le = bytes.fromhex(sample['le'])
    be = bytes.fromhex(sample['be'])
    want = build(ts, typename, sample['value'])
    for order, raw in (('LE', le), ('BE', be)):
        got = ts.deserialize_cdr(raw, typename)
        compare(ts, typename, got, want, f'{typename}({order})', errors)
    ours_le = bytes(ts.serialize_cdr(want, typename, little_endian=True))
    ours_be = bytes(ts.serialize_cdr(want, typename, little_endian=False))
    if ours_le != le:
        errors.append(f'{typename}: LE bytes differ\n  rosbags {ours_le.hex()}\n  rust    {le.hex()}')
    if ours_be != be:
        errors.append(f'{typename}: BE bytes differ\n  rosbags {ours_be.hex()}\n  rust    {be.hex()}')
    msgdef, _ = ts.generate_msgdef(typename, ros_version=2)
    definition = sample['definition']
    for line in MISSING_IN_STORE[store]:
        definition = definition.replace(line, '')
    if msgdef != definition:
        errors.append(f'{typename}: definition differs\n--- rosbags\n{msgdef}--- rust\n'
                      f'{sample["definition"]}---')
    return errors


def main():
    if len(sys.argv) != 2:
        print('usage: check_ros_messages.py SAMPLES.json', file=sys.stderr)
        return 2
    with open(sys.argv[1], encoding='utf-8') as f:
        samples = json.load(f)
    passed = failed = 0
    for store in (Stores.ROS2_HUMBLE, Stores.ROS2_JAZZY):
        ts = get_typestore(store)
        for sample in samples:
            try:
                errors = check_sample(ts, store, sample)
            except Exception as exc:  # a decoding failure is a finding, not a crash
                errors = [f'{sample["type"]}: {type(exc).__name__}: {exc}']
            if errors:
                failed += 1
                for e in errors:
                    print(f'FAIL [{store.name}] {e}')
            else:
                passed += 1
    print(f'interop: {passed} passed, {failed} failed')
    return 1 if failed or not samples else 0


if __name__ == '__main__':
    sys.exit(main())
