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

/// Runs `tubecert ARGS` in the directory `dir` (relative paths in `args`
/// are read from there).
pub fn tubecert_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tubecert"))
        .args(args)
        .current_dir(dir)
        .env_remove("TUBECERT_KEY")
        .output()
        .expect("the binary runs")
}

/// The exit code (-1 when a signal ended the run).
pub fn code(o: &Output) -> i32 {
    o.status.code().unwrap_or(-1)
}

/// [`tubecert_in`], asserting the exit code as [`expect`] does.
pub fn expect_in(dir: &Path, code: i32, args: &[&str]) -> Output {
    let o = tubecert_in(dir, args);
    assert_eq!(
        o.status.code(),
        Some(code),
        "tubecert {}: {}",
        args.join(" "),
        text(&o)
    );
    o
}

/// Asserts that the output (standard output, then standard error) contains
/// every one of `parts` (the message gives the whole output).
pub fn says(o: &Output, parts: &[&str]) {
    let t = text(o);
    for p in parts {
        assert!(t.contains(p), "{p:?} is not in: {t}");
    }
}

/// Asserts that the output contains none of `parts`.
pub fn never_says(o: &Output, parts: &[&str]) {
    let t = text(o);
    for p in parts {
        assert!(!t.contains(p), "{p:?} is in: {t}");
    }
}

/// Sets a file's permission bits (a key as a user keeps it: 0600); nothing
/// off Unix.
pub fn set_mode(p: &Path, mode: u32) {
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt as _;
        std::fs::set_permissions(p, std::fs::Permissions::from_mode(mode)).unwrap();
    }
    let _ = (p, mode);
}
