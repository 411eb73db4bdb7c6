//! Ed25519 signing keys as PEM files (docs/formats.md §3).
//!
//! Secret keys are PKCS#8 (`-----BEGIN PRIVATE KEY-----`, RFC 8410), public
//! keys SubjectPublicKeyInfo (`-----BEGIN PUBLIC KEY-----`), so that
//! `openssl pkeyutl` reads the same files. A key is named by its
//! [`key_id`]: `sha256:` followed by the lower-case hex SHA-256 of the raw
//! 32-byte public key.
//!
//! Users: `tubecert keygen` ([`write_key_pair`]), the signer
//! ([`read_secret_key`]) and the verifier ([`read_public_key`]). Loading
//! looks at the PEM label and the algorithm identifier first, so that a
//! secret key given where a public one is expected (or the reverse), an RSA
//! or EC key, or a garbled file each get their own error rather than a
//! generic decoding failure.

use std::fs;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use ed25519_dalek::pkcs8::spki::der::{self, pem::LineEnding};
use ed25519_dalek::pkcs8::spki::SubjectPublicKeyInfoRef;
use ed25519_dalek::pkcs8::{
    DecodePrivateKey, DecodePublicKey, EncodePrivateKey, EncodePublicKey, PrivateKeyInfo,
};
use ed25519_dalek::{SigningKey, VerifyingKey};

/// Largest key file accepted, in bytes (a PEM Ed25519 key is about 120).
pub const MAX_KEY_BYTES: u64 = 64 * 1024;

/// File name of the secret key written by [`write_key_pair`].
pub const SECRET_KEY_FILE: &str = "tubecert.key";

/// File name of the public key written by [`write_key_pair`].
pub const PUBLIC_KEY_FILE: &str = "tubecert.pub";

pub use super::key_id::{key_id, spki_der, spki_key_id};

/// The Ed25519 algorithm identifier, `id-Ed25519` = 1.3.101.112 (RFC 8410).
const ED25519_OID: &str = "1.3.101.112";

/// Why a key could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum KeyError {
    /// The file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The OS error.
        source: std::io::Error,
    },
    /// Not PEM text, or PEM whose base64 or DER content is broken.
    #[error("{path}: not a readable PEM key file: {detail}")]
    Garbled {
        /// The file.
        path: String,
        /// What is wrong.
        detail: String,
    },
    /// A secret key was given where a public key is expected.
    #[error("{path}: this is a secret (private) key; give the public key (tubecert.pub, `BEGIN PUBLIC KEY`) here")]
    SecretWherePublicExpected {
        /// The file.
        path: String,
    },
    /// A public key was given where a secret key is expected.
    #[error("{path}: this is a public key; signing needs the secret key (tubecert.key, `BEGIN PRIVATE KEY`)")]
    PublicWhereSecretExpected {
        /// The file.
        path: String,
    },
    /// A PEM block of another kind (certificate, RSA/EC key, encrypted key…).
    #[error("{path}: PEM block {label:?} is not {expected}")]
    WrongLabel {
        /// The file.
        path: String,
        /// The label found after `BEGIN`.
        label: String,
        /// What was expected.
        expected: &'static str,
    },
    /// A PKCS#8 / SPKI key of another algorithm.
    #[error("{path}: key algorithm {oid} is not Ed25519 ({ED25519_OID})")]
    WrongAlgorithm {
        /// The file.
        path: String,
        /// The algorithm's object identifier.
        oid: String,
    },
    /// An Ed25519 key whose content is invalid (inconsistent key pair, a
    /// public key that is not a curve point or has small order).
    #[error("{path}: invalid Ed25519 key: {detail}")]
    Invalid {
        /// The file.
        path: String,
        /// What is wrong.
        detail: String,
    },
    /// `keygen` would overwrite an existing key file.
    #[error("{path} already exists; not overwriting a key (use --force to replace it)")]
    Exists {
        /// The existing file.
        path: String,
    },
}

/// A new secret key from the operating system's random number generator.
pub fn generate() -> SigningKey {
    SigningKey::generate(&mut rand_core::OsRng)
}

/// The PKCS#8 PEM text of a secret key (it includes the public key,
/// PKCS#8 v2 / RFC 5958). Keep it secret: never print it.
pub fn secret_key_pem(key: &SigningKey) -> der::zeroize::Zeroizing<String> {
    key.to_pkcs8_pem(LineEnding::LF)
        .expect("encoding a 32-byte Ed25519 key as PKCS#8 cannot fail")
}

/// The SPKI PEM text of a public key.
pub fn public_key_pem(key: &VerifyingKey) -> String {
    key.to_public_key_pem(LineEnding::LF)
        .expect("encoding a 32-byte Ed25519 public key as SPKI cannot fail")
}

/// Reads a secret key file (PKCS#8 PEM).
pub fn read_secret_key(path: &Path) -> Result<SigningKey, KeyError> {
    let text = read_text(path)?;
    parse_secret_key_pem(&text, &path.display().to_string())
}

/// Reads a public key file (SPKI PEM).
pub fn read_public_key(path: &Path) -> Result<VerifyingKey, KeyError> {
    let text = read_text(path)?;
    parse_public_key_pem(&text, &path.display().to_string())
}

/// Parses PKCS#8 PEM text; `name` is used in errors.
pub fn parse_secret_key_pem(text: &str, name: &str) -> Result<SigningKey, KeyError> {
    let (label, doc) = decode_pem(text, name)?;
    match label.as_str() {
        "PRIVATE KEY" => {}
        "PUBLIC KEY" => return Err(KeyError::PublicWhereSecretExpected { path: name.into() }),
        _ => {
            return Err(wrong_label(
                name,
                label,
                "an unencrypted PKCS#8 `PRIVATE KEY`",
            ))
        }
    }
    let info = PrivateKeyInfo::try_from(doc.as_slice())
        .map_err(|e| garbled(name, format!("PKCS#8: {e}")))?;
    ed25519_only(name, info.algorithm.oid.to_string())?;
    SigningKey::from_pkcs8_der(&doc).map_err(|e| invalid(name, e.to_string()))
}

/// Parses SPKI PEM text; `name` is used in errors. Weak (small-order) keys
/// are refused: no signature verifies under strict verification with them.
pub fn parse_public_key_pem(text: &str, name: &str) -> Result<VerifyingKey, KeyError> {
    let (label, doc) = decode_pem(text, name)?;
    match label.as_str() {
        "PUBLIC KEY" => {}
        "PRIVATE KEY"
        | "ENCRYPTED PRIVATE KEY"
        | "RSA PRIVATE KEY"
        | "EC PRIVATE KEY"
        | "OPENSSH PRIVATE KEY" => {
            return Err(KeyError::SecretWherePublicExpected { path: name.into() })
        }
        _ => return Err(wrong_label(name, label, "an SPKI `PUBLIC KEY`")),
    }
    let info = SubjectPublicKeyInfoRef::try_from(doc.as_slice())
        .map_err(|e| garbled(name, format!("SPKI: {e}")))?;
    ed25519_only(name, info.algorithm.oid.to_string())?;
    let key = VerifyingKey::from_public_key_der(&doc).map_err(|e| invalid(name, e.to_string()))?;
    if key.is_weak() {
        return Err(invalid(name, "the public key has small order".into()));
    }
    Ok(key)
}

/// A PEM block of another kind than the one `expected`.
fn wrong_label(name: &str, label: String, expected: &'static str) -> KeyError {
    KeyError::WrongLabel {
        path: name.into(),
        label,
        expected,
    }
}

/// Refuses a key of any algorithm but Ed25519.
fn ed25519_only(name: &str, oid: String) -> Result<(), KeyError> {
    if oid == ED25519_OID {
        return Ok(());
    }
    Err(KeyError::WrongAlgorithm {
        path: name.into(),
        oid,
    })
}

fn invalid(name: &str, detail: String) -> KeyError {
    KeyError::Invalid {
        path: name.into(),
        detail,
    }
}

fn garbled(name: &str, detail: String) -> KeyError {
    KeyError::Garbled {
        path: name.into(),
        detail,
    }
}

/// The label and DER bytes of the single PEM block in `text`; the DER is
/// not parsed yet, so that the label can be judged first.
fn decode_pem(
    text: &str,
    name: &str,
) -> Result<(String, der::zeroize::Zeroizing<Vec<u8>>), KeyError> {
    if !text.trim_start().starts_with("-----BEGIN ") {
        return Err(garbled(name, "no `-----BEGIN …-----` line".into()));
    }
    // The PEM decoder wants exactly one block with nothing around it but
    // line breaks; tolerate surrounding whitespace as openssl does.
    let mut owned = String::with_capacity(text.len() + 1);
    owned.push_str(text.trim());
    owned.push('\n');
    let (label, der) =
        der::pem::decode_vec(owned.as_bytes()).map_err(|e| garbled(name, e.to_string()))?;
    // Zeroizing: for a secret key these bytes are the key.
    Ok((label.to_string(), der::zeroize::Zeroizing::new(der)))
}

fn read_text(path: &Path) -> Result<String, KeyError> {
    use std::io::Read;
    let io = |source| KeyError::Io {
        path: path.display().to_string(),
        source,
    };
    let file = fs::File::open(path).map_err(io)?;
    let mut bytes = Vec::new();
    file.take(MAX_KEY_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() as u64 > MAX_KEY_BYTES {
        return Err(garbled(
            &path.display().to_string(),
            format!("larger than {MAX_KEY_BYTES} bytes"),
        ));
    }
    String::from_utf8(bytes).map_err(|_| {
        garbled(
            &path.display().to_string(),
            "not text (invalid UTF-8)".into(),
        )
    })
}

/// The files written by [`write_key_pair`].
#[derive(Debug, Clone)]
pub struct KeyPairFiles {
    /// `DIR/tubecert.key`, mode 0600.
    pub secret: PathBuf,
    /// `DIR/tubecert.pub`.
    pub public: PathBuf,
    /// [`key_id`] of the public key.
    pub key_id: String,
}

/// Writes `bytes` to `path` (in `dir`) without ever following a symlink:
/// into a new temporary file in `dir` (`create_new`, so an existing file or
/// symlink of that name is an error, and on unix with `mode` set by `open`,
/// never readable by others even briefly), synced, then renamed over
/// `path` — which replaces a symlink at `path` itself, not its target.
fn replace_file(dir: &Path, path: &Path, bytes: &[u8], mode: u32) -> std::io::Result<()> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    let mut opts = fs::OpenOptions::new();
    opts.write(true).create_new(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        opts.mode(mode);
    }
    #[cfg(not(unix))]
    let _ = mode;
    let written = (|| {
        let mut f = opts.open(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        fs::rename(&tmp, path)
    })();
    if written.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    written
}

/// Writes `key` as `dir/tubecert.key` (PKCS#8 PEM) and `dir/tubecert.pub`
/// (SPKI PEM), creating `dir` if needed.
///
/// The secret key is written to a new temporary file in `dir` that is
/// created with mode 0600 (on unix; the mode is set by `open`, so the file is
/// never readable by others, not even briefly) and then renamed into place.
/// Existing key files are refused unless `force`; with `force` they are
/// replaced, and a symlink in their place is replaced itself — its target
/// is never written (both files go through [`replace_file`]).
pub fn write_key_pair(dir: &Path, key: &SigningKey, force: bool) -> Result<KeyPairFiles, KeyError> {
    let io = |path: &Path| {
        let path = path.display().to_string();
        move |source| KeyError::Io { path, source }
    };
    fs::create_dir_all(dir).map_err(io(dir))?;
    let secret = dir.join(SECRET_KEY_FILE);
    let public = dir.join(PUBLIC_KEY_FILE);
    if !force {
        for p in [&secret, &public] {
            // symlink_metadata: a dangling symlink also counts as existing.
            if fs::symlink_metadata(p).is_ok() {
                return Err(KeyError::Exists {
                    path: p.display().to_string(),
                });
            }
        }
    }
    replace_file(dir, &secret, secret_key_pem(key).as_bytes(), 0o600).map_err(io(&secret))?;
    let vk = key.verifying_key();
    replace_file(dir, &public, public_key_pem(&vk).as_bytes(), 0o644).map_err(io(&public))?;
    Ok(KeyPairFiles {
        secret,
        public,
        key_id: key_id(&vk),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    #[cfg(unix)]
    fn force_replaces_symlinks_and_never_writes_their_targets() {
        let dir =
            std::env::temp_dir().join(format!("tubecert-keys-symlink-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        let victim = dir.join("victim.txt");
        let victim_secret = dir.join("victim-secret.txt");
        fs::write(&victim, "precious").unwrap();
        fs::write(&victim_secret, "precious too").unwrap();
        let keys = dir.join("keys");
        fs::create_dir_all(&keys).unwrap();
        std::os::unix::fs::symlink(&victim, keys.join(PUBLIC_KEY_FILE)).unwrap();
        std::os::unix::fs::symlink(&victim_secret, keys.join(SECRET_KEY_FILE)).unwrap();
        assert!(matches!(
            write_key_pair(&keys, &fixed_key(3), false),
            Err(KeyError::Exists { .. })
        ));
        write_key_pair(&keys, &fixed_key(3), true).unwrap();
        assert_eq!(fs::read_to_string(&victim).unwrap(), "precious");
        assert_eq!(fs::read_to_string(&victim_secret).unwrap(), "precious too");
        for f in [PUBLIC_KEY_FILE, SECRET_KEY_FILE] {
            let m = fs::symlink_metadata(keys.join(f)).unwrap();
            assert!(m.file_type().is_file(), "{f} is still a symlink");
        }
        read_public_key(&keys.join(PUBLIC_KEY_FILE)).unwrap();
        let _ = fs::remove_dir_all(&dir);
    }

    fn fixed_key(byte: u8) -> SigningKey {
        SigningKey::from_bytes(&[byte; 32])
    }

    #[test]
    fn pem_round_trip_keeps_both_keys() {
        let sk = fixed_key(7);
        let back = parse_secret_key_pem(&secret_key_pem(&sk), "k").expect("own PKCS#8 reads back");
        assert_eq!(back.to_bytes(), sk.to_bytes());
        let vk = parse_public_key_pem(&public_key_pem(&sk.verifying_key()), "p")
            .expect("own SPKI reads back");
        assert_eq!(vk, sk.verifying_key());
    }

    #[test]
    fn crlf_and_surrounding_whitespace_are_accepted() {
        let pem = public_key_pem(&fixed_key(4).verifying_key()).replace('\n', "\r\n");
        let text = format!("\n  {pem}\n\n");
        assert_eq!(
            parse_public_key_pem(&text, "p").expect("CRLF PEM reads"),
            fixed_key(4).verifying_key()
        );
    }

    #[test]
    fn key_id_is_sha256_of_raw_public_key() {
        let vk = fixed_key(1).verifying_key();
        let id = key_id(&vk);
        assert_eq!(
            id,
            format!("sha256:{}", crate::canonical::sha256_hex(&vk.to_bytes()))
        );
        assert_eq!(id.len(), "sha256:".len() + 64);
        assert_ne!(id, key_id(&fixed_key(2).verifying_key()));
    }

    #[test]
    fn public_key_given_as_secret_is_named() {
        let pem = public_key_pem(&fixed_key(3).verifying_key());
        let err = parse_secret_key_pem(&pem, "x.pub").unwrap_err();
        assert!(
            matches!(err, KeyError::PublicWhereSecretExpected { .. }),
            "{err}"
        );
    }

    #[test]
    fn secret_key_given_as_public_is_named() {
        let pem = secret_key_pem(&fixed_key(3));
        let err = parse_public_key_pem(&pem, "x.key").unwrap_err();
        assert!(
            matches!(err, KeyError::SecretWherePublicExpected { .. }),
            "{err}"
        );
    }

    #[test]
    fn garbled_pem_is_named() {
        for text in [
            "",
            "hello",
            "-----BEGIN PUBLIC KEY-----\n!!!!\n-----END PUBLIC KEY-----\n",
        ] {
            let err = parse_public_key_pem(text, "g").unwrap_err();
            assert!(matches!(err, KeyError::Garbled { .. }), "{text:?}: {err}");
        }
        // Valid base64 whose DER is not SPKI.
        let err = parse_public_key_pem(
            "-----BEGIN PUBLIC KEY-----\nAAAA\n-----END PUBLIC KEY-----\n",
            "g",
        )
        .unwrap_err();
        assert!(matches!(err, KeyError::Garbled { .. }), "{err}");
    }

    #[test]
    fn certificate_pem_is_wrong_label() {
        let err = parse_public_key_pem(
            "-----BEGIN CERTIFICATE-----\nAAAA\n-----END CERTIFICATE-----\n",
            "c",
        )
        .unwrap_err();
        assert!(matches!(err, KeyError::WrongLabel { .. }), "{err}");
    }

    #[test]
    fn non_ed25519_public_key_is_wrong_algorithm() {
        // An X25519 SPKI key (OID 1.3.101.110), the RFC 8410 §10.1 example.
        let pem = "-----BEGIN PUBLIC KEY-----\nMCowBQYDK2VuAyEAGb9ECWmEzf6FQbrBZ9w7lshQhqowtrbLDFw4rXAxZuE=\n-----END PUBLIC KEY-----\n";
        let err = parse_public_key_pem(pem, "x").unwrap_err();
        assert!(
            matches!(&err, KeyError::WrongAlgorithm { oid, .. } if oid == "1.3.101.110"),
            "{err}"
        );
    }

    #[test]
    fn keygen_refuses_to_overwrite_without_force() {
        let dir = std::env::temp_dir().join(format!("tubecert-keys-test-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        let first = write_key_pair(&dir, &fixed_key(9), false).expect("fresh directory");
        let err = write_key_pair(&dir, &fixed_key(10), false).unwrap_err();
        assert!(matches!(err, KeyError::Exists { .. }), "{err}");
        // Still the first key.
        assert_eq!(
            read_secret_key(&first.secret).expect("readable").to_bytes(),
            [9; 32]
        );
        let second = write_key_pair(&dir, &fixed_key(10), true).expect("forced");
        assert_eq!(
            read_secret_key(&second.secret)
                .expect("readable")
                .to_bytes(),
            [10; 32]
        );
        assert_eq!(
            read_public_key(&second.public).expect("readable"),
            fixed_key(10).verifying_key()
        );
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let mode = fs::metadata(&second.secret)
                .expect("exists")
                .permissions()
                .mode();
            assert_eq!(mode & 0o777, 0o600);
        }
        let _ = fs::remove_dir_all(&dir);
    }
}
