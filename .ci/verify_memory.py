#!/usr/bin/env python3
"""Peak memory of `tubecert verify` on hostile certificates (issue 12): a
golden certificate with ~60 MB of tiny objects added where a forger can put
them (an unknown member, a free-form `detail`), whose tree would cost some
90 bytes per input byte. Usage: `verify_memory.py TUBECERT CERT PUBKEY
WORKDIR`. Prints the peak resident size per case and exits 1 if one is
above 4x the file size plus 64 MiB (a small multiple of the input), or if
the certificate is not rejected."""
import json
import os
import subprocess
import sys

LIMIT_FACTOR, LIMIT_EXTRA = 4, 64 << 20


def main() -> int:
    tubecert, cert, pub, work = sys.argv[1:5]
    base = json.load(open(cert))
    n = (60 << 20) // 8
    junk = "[" + ",".join(['{"a":0}'] * n) + "]"
    cases = {}
    top = json.dumps(base)
    cases["unknown-member"] = top[:-1] + ', "junk": ' + junk + "}"
    marker = '"__junk__"'
    base["obligations"][0]["detail"]["junk"] = "__junk__"
    cases["detail-member"] = json.dumps(base).replace(marker, junk, 1)
    failed = 0
    for name, text in cases.items():
        path = f"{work}/hostile-{name}.json"
        open(path, "w").write(text)
        out = open(f"{path}.out", "w")
        child = subprocess.Popen([tubecert, "verify", path, "--pubkey", pub], stdout=out, stderr=subprocess.STDOUT)
        _, status, usage = os.wait4(child.pid, 0)  # this child's own peak
        code = os.waitstatus_to_exitcode(status)
        said = open(f"{path}.out").read().strip()
        peak = usage.ru_maxrss * 1024
        size = len(text)
        ok = code == 1 and "REJECTED" in said and peak <= LIMIT_FACTOR * size + LIMIT_EXTRA
        print(f"{name}: {size / 1e6:.1f} MB, peak {peak / 1e6:.0f} MB ({peak / size:.1f}x), exit {code}: {said[:120]}")
        if not ok:
            failed += 1
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
