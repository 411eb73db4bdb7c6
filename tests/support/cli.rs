//! Running the `tubecert` binary from a test: the command (without
//! `TUBECERT_KEY` from the environment), a fresh scratch directory, paths as
//! arguments, and the output as text.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs `tubecert ARGS` (the test's own build of the binary).
pub fn tubecert(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tubecert"))
        .args(args)
        .env_remove("TUBECERT_KEY")
        .output()
        .expect("the binary runs")
}

/// A new empty directory `tubecert-PREFIX-NAME-PID` under the system's
/// temporary directory.
pub fn tmpdir(prefix: &str, name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tubecert-{prefix}-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A path as an argument.
pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Standard output, then standard error.
pub fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// Runs `tubecert ARGS` and asserts that it exits with `code` (the message
/// names the arguments and gives the output).
pub fn expect(code: i32, args: &[&str]) -> Output {
    let o = tubecert(args);
    assert_eq!(
        o.status.code(),
        Some(code),
        "tubecert {}: {}",
        args.join(" "),
        text(&o)
    );
    o
}
