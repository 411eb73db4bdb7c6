//! What the import tests share: running the binary in `scenarios/import/`.
#![allow(dead_code)]

use std::process::Command;

/// The repository root.
pub fn root() -> std::path::PathBuf {
    std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `scenarios/import/`.
pub fn dir() -> std::path::PathBuf {
    root().join("scenarios/import")
}

/// Runs `tubecert ARGS` in `scenarios/import/`: exit code, stdout, stderr.
pub fn tubecert<S: AsRef<str>>(args: &[S]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_tubecert"))
        .args(args.iter().map(AsRef::as_ref))
        .current_dir(dir())
        .output()
        .expect("run tubecert");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Runs `tubecert ARGS` in `scenarios/import/` and asserts a refusal: exit
/// 2 and no panic. Standard error.
pub fn refused<S: AsRef<str> + std::fmt::Debug>(args: &[S]) -> String {
    let (code, _, err) = tubecert(args);
    assert_eq!(code, 2, "{args:?}: {err}");
    assert!(!err.contains("panicked"), "{err}");
    err
}

/// A fresh temporary directory named for `what` and this process.
pub fn temp_dir(what: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("tubecert-{what}-{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}
