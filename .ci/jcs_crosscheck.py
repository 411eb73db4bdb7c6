#!/usr/bin/env python3
"""tubecert's RFC 8785 canonical JSON against an independent implementation
(the `rfc8785` package from PyPI, by Trail of Bits): zero byte differences.

Usage: `jcs_crosscheck.py TUBECERT PUBKEY WORKDIR CERT...`.

- Every certificate given: the bytes `tubecert verify --dump-canonical`
  writes (the body without `signature`, what is signed) must be
  `rfc8785.dumps` of the same body read by Python's `json`.
- 10^5 doubles, deterministic: random bit patterns, subnormals, integers near
  2^53 (and 2^54, 2^60), powers of ten and their neighbours, exact ties of
  the shortest digits (x.25, x.75 near 1e15), short decimals, -0, the
  extremes. They are written as JSON text (Python's shortest repr, or 17
  significant digits in exponent form, which read back as the same double),
  canonicalised by tubecert from the text, and compared with `rfc8785.dumps`
  of the doubles, number by number.

`--dump-canonical` dumps any JSON object's canonical form before
verification, so the numbers ride in an object that then fails to verify
(exit 1, expected)."""
import json
import math
import random
import struct
import subprocess
import sys

import rfc8785

COUNT = 100_000


def from_bits(b: int) -> float:
    return struct.unpack("<d", struct.pack("<Q", b))[0]


def doubles(rng: random.Random) -> list:
    xs = [0.0, -0.0, 5e-324, -5e-324, 2.2250738585072014e-308, 1.7976931348623157e308,
          -1.7976931348623157e308, 1e21, 1e-7, 1e-6, 9.999999999999997e-7, 1e23]
    for k in range(-324, 309):  # powers of ten and both neighbours
        try:
            p = float(f"1e{k}")
        except OverflowError:
            continue
        xs += [p, -p, math.nextafter(p, 0.0), math.nextafter(p, math.inf)]
    for base in (2**53, 2**54, 2**60, 10**15, 10**21):
        for d in range(-600, 601):
            xs.append(float(base + d))
            xs.append(-float(base + d))
    for _ in range(5000):  # exact ties of the shortest digits: i/4 + 1e15
        xs.append(rng.randrange(1 << 53) / 4 + 1e15)
    for _ in range(10000):  # subnormals
        xs.append(from_bits(rng.randrange(1, 1 << 52)) * rng.choice((1, -1)))
    for _ in range(10000):  # short decimals
        xs.append(float(f"{rng.randrange(1, 10**rng.randrange(1, 8))}e{rng.randrange(-30, 30)}"))
    for _ in range(5000):  # integers below 2^53
        xs.append(float(rng.randrange(-(2**53), 2**53)))
    while len(xs) < COUNT:  # random bit patterns, finite only
        x = from_bits(rng.getrandbits(64))
        if x == x and abs(x) != float("inf"):
            xs.append(x)
    return xs[:COUNT]


def text_of(x: float, rng: random.Random) -> str:
    # Python's repr is the shortest round trip; %.17e reads back exactly too.
    return repr(x) if rng.random() < 0.5 else "%.17e" % x


def main() -> int:
    tubecert, pub, work = sys.argv[1:4]
    certs = sys.argv[4:]
    failures = 0

    def dump(path: str) -> bytes:
        out = f"{work}/jcs-dump.bin"
        subprocess.run([tubecert, "verify", path, "--pubkey", pub, "--dump-canonical", out, "--quiet"],
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        return open(out, "rb").read()

    for cert in certs:
        body = json.load(open(cert))
        body.pop("signature", None)
        ours, theirs = dump(cert), rfc8785.dumps(body)
        if ours != theirs:
            failures += 1
            at = next((i for i, (a, b) in enumerate(zip(ours, theirs)) if a != b), min(len(ours), len(theirs)))
            print(f"{cert}: canonical bytes differ at byte {at}: ours {ours[at - 40:at + 40]!r}, rfc8785 {theirs[at - 40:at + 40]!r}")
    print(f"{len(certs)} certificates: {len(certs) - failures} byte-identical to rfc8785")

    rng = random.Random(8785)
    xs = doubles(rng)
    path = f"{work}/jcs-numbers.json"
    with open(path, "w") as f:
        f.write('{"signature": {}, "n": [' + ",".join(text_of(x, rng) for x in xs) + "]}")
    ours = dump(path)
    prefix, suffix = b'{"n":[', b"]}"
    if not (ours.startswith(prefix) and ours.endswith(suffix)):
        print(f"unexpected canonical form of the numbers document: {ours[:80]!r}")
        return 1
    got = ours[len(prefix):-len(suffix)].split(b",")
    want = [rfc8785.dumps(x) for x in xs]
    differ = [(x, g, w) for x, g, w in zip(xs, got, want) if g != w]
    if len(got) != len(want):
        print(f"{len(got)} numbers written for {len(want)} read")
        failures += 1
    for x, g, w in differ[:20]:
        print(f"{x!r} ({struct.unpack('<Q', struct.pack('<d', x))[0]:016x}): ours {g.decode()}, rfc8785 {w.decode()}")
    print(f"{len(xs)} numbers: {len(xs) - len(differ)} byte-identical to rfc8785, {len(differ)} differ")
    return 1 if failures or differ else 0


if __name__ == "__main__":
    sys.exit(main())
