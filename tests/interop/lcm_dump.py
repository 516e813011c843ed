#!/usr/bin/env python3
"""A generic LCM peer for selfother's interop tests, over the Python classes that PyPI lcm's
`lcm-gen -p` generates. It knows no type: it walks each class's `__slots__`, `__typenames__`
and `__dimensions__`.

Usage:
    lcm_dump.py PYDIR decode
        Reads lines `TYPE HEX` on stdin (TYPE the LCM name `package.name_t`, HEX the whole
        message, fingerprint first), decodes each with the generated class, and prints a record.
    lcm_dump.py PYDIR fill SEED MAX_LEN COUNT TYPE...
        Builds COUNT random values of each TYPE (variable arrays of at most MAX_LEN elements),
        encodes each and prints a record.
    lcm_dump.py PYDIR fingerprints TYPE...
        Prints `TYPE 0x<16 hex digits>` per TYPE, from the generated class.

PYDIR is where `lcm-gen -p --ppath PYDIR` wrote the packages.

A record is `== TYPE`, then either one `!! reason` line or the canonical dump (one `path value`
line per scalar, paths like `a.b[2][0].c`; integers in decimal, byte 0..255, boolean 0/1,
float and double `0x` + the hex of their bits, strings `s:` + the hex of their UTF-8 bytes)
and `>> HEX` of the encoding (decode: the re-encoding of the decoded value).
"""

import importlib
import random
import struct
import sys
from io import BytesIO

INT_RANGES = {
    "int8_t": (-(2**7), 2**7 - 1),
    "int16_t": (-(2**15), 2**15 - 1),
    "int32_t": (-(2**31), 2**31 - 1),
    "int64_t": (-(2**63), 2**63 - 1),
    "byte": (0, 255),
}
FLOAT_QUIET_NAN = 0x7FC00000
DOUBLE_QUIET_NAN = 0x7FF8000000000000
STRING_PIECES = ["a", "Z", "0", " ", "_", "~", "\t", "\x7f", "é", "ß", "→", "日", "本", "🤖"]


def lcm_class(typename):
    """The generated class of `package.name_t` (or `name_t` without a package)."""
    package, _, name = typename.rpartition(".")
    module = importlib.import_module(package if package else name)
    return getattr(module, name)


def members(cls):
    return zip(cls.__slots__, cls.__typenames__, cls.__dimensions__)


def sizes(obj, dims):
    """The dimensions of a member of `obj`: constants, or the values of its size members."""
    return [d if isinstance(d, int) else getattr(obj, d) for d in (dims or [])]


def join(path, field):
    return f"{path}.{field}" if path else field


# ---- the canonical dump ----


def dump_scalar(out, path, typename, value):
    if typename in INT_RANGES:
        out.append(f"{path} {int(value)}")
    elif typename == "boolean":
        out.append(f"{path} {int(bool(value))}")
    elif typename == "float":
        out.append(f"{path} 0x{struct.pack('>f', value).hex()}")
    elif typename == "double":
        out.append(f"{path} 0x{struct.pack('>d', value).hex()}")
    elif typename == "string":
        out.append(f"{path} s:{value.encode('utf-8').hex()}")
    else:
        dump_struct(out, path, value)


def dump_value(out, path, typename, dims, value):
    if not dims:
        dump_scalar(out, path, typename, value)
        return
    for i in range(dims[0]):
        dump_value(out, f"{path}[{i}]", typename, dims[1:], value[i])


def dump_struct(out, path, obj):
    for name, typename, dims in members(type(obj)):
        dump_value(out, join(path, name), typename, sizes(obj, dims), getattr(obj, name))


def record(typename, obj):
    lines = [f"== {typename}"]
    dump_struct(lines, "", obj)
    lines.append(f">> {obj.encode().hex()}")
    return lines


# ---- decode ----


def decode_line(line):
    typename, sep, hexdata = line.partition(" ")
    if not sep:
        return [f"== {line}", "!! expected a line 'TYPE HEX'"]
    try:
        cls = lcm_class(typename)
    except (ImportError, AttributeError, ValueError):
        return [f"== {typename}", "!! unknown type"]
    try:
        data = bytes.fromhex(hexdata)
    except ValueError:
        return [f"== {typename}", "!! bad hex"]
    buf = BytesIO(data)
    try:
        obj = cls.decode(buf)
    except Exception as e:  # the generated decoders raise struct.error, ValueError, ...
        return [f"== {typename}", f"!! decode failed: {type(e).__name__}: {e}"]
    left = len(buf.read())
    if left:
        return [f"== {typename}", f"!! {left} bytes left over"]
    return record(typename, obj)


# ---- fill ----


def random_int(rng, typename):
    lo, hi = INT_RANGES[typename]
    if rng.randrange(8) == 0:
        return rng.choice([lo, hi, 0, max(lo, -1), 1])
    return rng.randint(lo, hi)


def random_float(rng):
    """A float32 value (exactly representable; the only NaN is the quiet one)."""
    if rng.randrange(8) == 0:
        bits = rng.choice([0, 0x80000000, 0x7F800000, 0xFF800000, FLOAT_QUIET_NAN, 1, 0x3F800000])
    else:
        bits = rng.getrandbits(32)
        if (bits >> 23) & 0xFF == 0xFF and bits & 0x7FFFFF:
            bits = FLOAT_QUIET_NAN
    return struct.unpack(">f", struct.pack(">I", bits))[0]


def random_double(rng):
    """A double (the only NaN is the quiet one)."""
    if rng.randrange(8) == 0:
        bits = rng.choice(
            [0, 1 << 63, 0x7FF0 << 48, 0xFFF0 << 48, DOUBLE_QUIET_NAN, 1, 0x3FF0 << 48]
        )
    else:
        bits = rng.getrandbits(64)
        if (bits >> 52) & 0x7FF == 0x7FF and bits & ((1 << 52) - 1):
            bits = DOUBLE_QUIET_NAN
    return struct.unpack(">d", struct.pack(">Q", bits))[0]


def random_char(rng):
    if rng.randrange(4) == 0:
        while True:
            c = rng.randrange(1, 0x110000)
            if not 0xD800 <= c <= 0xDFFF:
                return chr(c)
    return rng.choice(STRING_PIECES)


def random_scalar(rng, typename, max_len):
    if typename in INT_RANGES:
        return random_int(rng, typename)
    if typename == "boolean":
        return rng.randrange(2) == 1
    if typename == "float":
        return random_float(rng)
    if typename == "double":
        return random_double(rng)
    if typename == "string":
        return "".join(random_char(rng) for _ in range(rng.randint(0, max_len)))
    return fill_struct(lcm_class(typename), rng, max_len)


def random_value(rng, typename, dims, max_len):
    if not dims:
        return random_scalar(rng, typename, max_len)
    if len(dims) == 1 and typename == "byte":
        # What the generated decoders produce for byte arrays.
        return bytes(rng.randrange(256) for _ in range(dims[0]))
    return [random_value(rng, typename, dims[1:], max_len) for _ in range(dims[0])]


def fill_struct(cls, rng, max_len):
    """A random value of `cls`. A member that a dimension names holds the length of its
    arrays, so it gets a length (0..max_len) before the arrays that use it are built."""
    obj = cls()
    size_members = {d for dims in cls.__dimensions__ if dims for d in dims if isinstance(d, str)}
    for name, typename, dims in members(cls):
        if name in size_members:
            setattr(obj, name, rng.randint(0, min(max_len, INT_RANGES[typename][1])))
        else:
            setattr(obj, name, random_value(rng, typename, sizes(obj, dims), max_len))
    return obj


# ---- main ----


def main(argv):
    if len(argv) < 3:
        sys.stderr.write(__doc__)
        return 2
    sys.path.insert(0, argv[1])
    mode, args = argv[2], argv[3:]
    out = []
    if mode == "decode" and not args:
        for line in sys.stdin:
            line = line.rstrip("\r\n")
            if line:
                out.extend(decode_line(line))
    elif mode == "fill" and len(args) >= 3:
        seed, max_len, count = int(args[0]), int(args[1]), int(args[2])
        for typename in args[3:]:
            cls = lcm_class(typename)
            for i in range(count):
                rng = random.Random(f"{seed}/{max_len}/{typename}/{i}")
                out.extend(record(typename, fill_struct(cls, rng, max_len)))
    elif mode == "fingerprints":
        for typename in args:
            (fingerprint,) = struct.unpack(">Q", lcm_class(typename)._get_packed_fingerprint())
            out.append(f"{typename} 0x{fingerprint:016x}")
    else:
        sys.stderr.write(__doc__)
        return 2
    sys.stdout.write("".join(line + "\n" for line in out))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
