#!/usr/bin/env python3
"""Independent check of a tubecert attestation with securesystemslib (the
DSSE implementation in-toto and TUF use; PyPI `securesystemslib[crypto]`).

usage: dsse_verify.py ENVELOPE.json PUB.pem [SCENARIO_FILE PLAN_FILE]

Verifies the DSSE signature (PAE, Ed25519) under the public key, whose key
id is computed here as the SPKI SHA-256 fingerprint; checks the in-toto
Statement v1 type and the tubecert predicate type; with the files written by
`tubecert extract`, checks that the subjects' digests are their SHA-256.
Exit 0 accepted, 1 rejected.
"""
import base64
import hashlib
import json
import sys

from cryptography.hazmat.primitives.serialization import (
    Encoding,
    PublicFormat,
    load_pem_public_key,
)
from securesystemslib.dsse import Envelope
from securesystemslib.signer import SSlibKey


def main() -> int:
    env_path, pem_path = sys.argv[1], sys.argv[2]
    pub = load_pem_public_key(open(pem_path, "rb").read())
    raw = pub.public_bytes(Encoding.Raw, PublicFormat.Raw)
    der = pub.public_bytes(Encoding.DER, PublicFormat.SubjectPublicKeyInfo)
    keyid = "SHA256:" + hashlib.sha256(der).hexdigest()
    key = SSlibKey(keyid, "ed25519", "ed25519", {"public": raw.hex()})
    env = Envelope.from_dict(json.load(open(env_path)))
    try:
        env.verify([key], 1)
    except Exception as e:  # securesystemslib raises VerificationError
        print(f"{env_path}: REJECTED by securesystemslib: {e}")
        return 1
    if env.payload_type != "application/vnd.in-toto+json":
        print(f"{env_path}: REJECTED: payloadType {env.payload_type}")
        return 1
    st = json.loads(env.payload)
    if st.get("_type") != "https://in-toto.io/Statement/v1":
        print(f"{env_path}: REJECTED: _type {st.get('_type')}")
        return 1
    if st.get("predicateType") != "https://tubecert.dev/attestation/certificate/v1":
        print(f"{env_path}: REJECTED: predicateType {st.get('predicateType')}")
        return 1
    if len(sys.argv) == 5:
        for subject, path in zip(st["subject"], sys.argv[3:5]):
            digest = hashlib.sha256(open(path, "rb").read()).hexdigest()
            if subject["digest"]["sha256"] != digest:
                print(f"{env_path}: REJECTED: subject {subject['name']} is not {path}")
                return 1
    print(f"{env_path}: accepted by securesystemslib (key {keyid}); subjects "
          + ", ".join(s["name"] for s in st["subject"]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
