//! Times `verify` on a forged ~6.4 MB certificate (issue 12): thousands of
//! agents and tens of thousands of obligation records, hashes recomputed,
//! signature not renewed. The signature is checked before any work that
//! grows faster than the file, so the rejection is cheap.
//!
//! ```text
//! cargo run --release --example dos_verify [-- BYTES]
//! ```
//! Prints the size, the rejection code and the best of 5 wall-clock times,
//! next to a baseline in the same run: verifying the genuine golden
//! certificate (26 KB) with its witnesses.

#[path = "../tests/resigned/mod.rs"]
mod resigned;

use std::path::Path;
use std::time::Instant;

use tubecert::cert::obligations::TrustedWitnessChecker;
use tubecert::cert::verify::verify_text;

fn best_of<F: FnMut()>(n: usize, mut f: F) -> f64 {
    (0..n)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let target: usize = std::env::args()
        .nth(1)
        .map(|s| s.parse())
        .transpose()?
        .unwrap_or(6_400_000);
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let genuine = std::fs::read_to_string(root.join("certificates/head-on-swap.json"))?;
    let key = tubecert::cert::keys::read_public_key(
        &root.join("certificates/TEST-ONLY-signing-key.pub.pem"),
    )?;
    let forged = resigned::forged_large(&genuine, target);
    let mut code = String::new();
    let t_forged = best_of(5, || {
        code = match verify_text(&forged, &[key], &TrustedWitnessChecker) {
            Ok(_) => "VERIFIED (wrong!)".into(),
            Err(r) => r.code().to_string(),
        }
    });
    let t_genuine = best_of(5, || {
        verify_text(&genuine, &[key], &TrustedWitnessChecker).expect("the golden verifies");
    });
    println!(
        "forged certificate: {} bytes, rejected as {code}, best of 5: {:.3} s ({:.1} MB/s)",
        forged.len(),
        t_forged,
        forged.len() as f64 / 1e6 / t_forged
    );
    println!(
        "baseline: genuine head-on-swap certificate, {} bytes, verified with witnesses, best of 5: {:.3} s",
        genuine.len(),
        t_genuine
    );
    Ok(())
}
