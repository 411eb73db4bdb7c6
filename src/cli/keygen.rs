//! `tubecert keygen --out DIR`: a new Ed25519 key pair for signing
//! certificates. Writes `DIR/tubecert.key` (PKCS#8 PEM, mode 0600) and
//! `DIR/tubecert.pub` (SPKI PEM); prints the paths and the key id, never the
//! secret key.

use std::path::PathBuf;

use super::{Exit, Format};
use crate::cert::keys;
use crate::term::outln;

/// Arguments of `keygen`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Directory to write tubecert.key and tubecert.pub into (created if missing).
    #[arg(long)]
    pub out: PathBuf,
    /// Replace existing key files.
    #[arg(long)]
    pub force: bool,
    /// Output format.
    #[arg(long, value_enum, default_value_t)]
    pub format: Format,
}

/// Generates and writes the key pair.
pub fn run(args: Args) -> anyhow::Result<Exit> {
    let key = keys::generate();
    let files = keys::write_key_pair(&args.out, &key, args.force)?;
    match args.format {
        Format::Human => {
            outln!(
                "secret key: {} (mode 0600; keep it secret)",
                files.secret.display()
            );
            outln!("public key: {}", files.public.display());
            outln!("key id:     {}", files.key_id);
        }
        Format::Json => println!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({
                "secret_key": files.secret.display().to_string(),
                "public_key": files.public.display().to_string(),
                "key_id": files.key_id,
            }))?
        ),
    }
    Ok(Exit::Ok)
}
