//! TRUSTED. How a key is named: [`key_id`] (the raw key's SHA-256) and
//! [`spki_key_id`] (the DER SubjectPublicKeyInfo's, as OpenSSL and cosign
//! users compute it). `verify` uses them to choose among the keys it is
//! given and to check the names a certificate records; reading and writing
//! key files is [`super::keys`].

use ed25519_dalek::VerifyingKey;

use crate::canonical::sha256_hex;

/// `sha256:` + lower-case hex SHA-256 of the raw 32-byte public key.
pub fn key_id(key: &VerifyingKey) -> String {
    format!("sha256:{}", sha256_hex(key.as_bytes()))
}

/// The SPKI fingerprint as cosign and OpenSSL users know it: `SHA256:` +
/// lower-case hex SHA-256 of the DER `SubjectPublicKeyInfo` (RFC 8410, the
/// body of the `BEGIN PUBLIC KEY` PEM). The same digest as
/// `openssl pkey -pubin -in tubecert.pub -outform DER | sha256sum`.
pub fn spki_key_id(key: &VerifyingKey) -> String {
    format!("SHA256:{}", sha256_hex(&spki_der(key)))
}

/// The DER `SubjectPublicKeyInfo` of an Ed25519 key: the fixed 12-byte
/// header `30 2a 30 05 06 03 2b 65 70 03 21 00` and the 32-byte key.
pub fn spki_der(key: &VerifyingKey) -> Vec<u8> {
    let mut der = vec![
        0x30, 0x2a, 0x30, 0x05, 0x06, 0x03, 0x2b, 0x65, 0x70, 0x03, 0x21, 0x00,
    ];
    der.extend_from_slice(key.as_bytes());
    der
}
