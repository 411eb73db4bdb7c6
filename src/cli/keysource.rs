//! Where the signing key comes from (`certify`, `gate`, `attest`):
//!
//! - `--key FILE`: a PKCS#8 PEM file. A file that its group or others may
//!   read (mode `& 0o077 ≠ 0`) gets a warning; with `--strict` it is refused;
//! - `--key -`: the PEM text on standard input (at most 64 KiB);
//! - no `--key`: the PEM text in the environment variable [`KEY_ENV`]
//!   (`TUBECERT_KEY`), as CI systems hand out secrets.

use std::io::Read as _;
use std::path::Path;

use ed25519_dalek::SigningKey;

use crate::cert::keys;
use crate::term::errln;

/// The environment variable holding the secret key's PEM text.
pub const KEY_ENV: &str = "TUBECERT_KEY";

/// Largest key text read from standard input or the environment.
const MAX_KEY_TEXT: u64 = 64 * 1024;

/// The mode bits a secret key file must not have (group and others).
#[cfg(unix)]
fn loose_mode(path: &Path) -> Option<u32> {
    use std::os::unix::fs::PermissionsExt as _;
    let mode = std::fs::metadata(path).ok()?.permissions().mode() & 0o777;
    (mode & 0o077 != 0).then_some(mode)
}

#[cfg(not(unix))]
fn loose_mode(_: &Path) -> Option<u32> {
    None
}

/// Loads the signing key (see the module documentation); the error is one
/// line for the user.
pub fn load(key: Option<&Path>, strict: bool) -> Result<SigningKey, String> {
    match key {
        Some(p) if p.as_os_str() == "-" => {
            let mut text = String::new();
            std::io::stdin()
                .take(MAX_KEY_TEXT + 1)
                .read_to_string(&mut text)
                .map_err(|e| format!("reading the secret key from standard input: {e}"))?;
            if text.len() as u64 > MAX_KEY_TEXT {
                return Err(format!(
                    "standard input: larger than {MAX_KEY_TEXT} bytes, not a key"
                ));
            }
            keys::parse_secret_key_pem(&text, "standard input").map_err(|e| e.to_string())
        }
        Some(p) => {
            // Read first: the mode advice is for a secret key only (a
            // public key given here is refused as such, not told to chmod).
            let key = keys::read_secret_key(p).map_err(|e| e.to_string())?;
            if let Some(mode) = loose_mode(p) {
                let what = format!(
                    "{}: the secret key is readable by group or others (mode {mode:04o}); `chmod 600 {}`",
                    p.display(),
                    p.display()
                );
                if strict {
                    return Err(format!("{what} (refused with --strict)"));
                }
                errln!("tubecert: warning: {what}");
            }
            Ok(key)
        }
        None => match std::env::var(KEY_ENV) {
            Ok(text) if text.len() as u64 <= MAX_KEY_TEXT => {
                keys::parse_secret_key_pem(&text, &format!("${KEY_ENV}")).map_err(|e| e.to_string())
            }
            Ok(_) => Err(format!("${KEY_ENV}: larger than {MAX_KEY_TEXT} bytes, not a key")),
            Err(_) => Err(format!(
                "no signing key: give --key FILE, --key - (standard input) or set {KEY_ENV} to the PEM text"
            )),
        },
    }
}
