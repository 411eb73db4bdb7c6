//! Running the `tubecert` binary from a test: the command (without
//! `TUBECERT_KEY` from the environment, in this or a given directory), a
//! fresh scratch directory, paths as arguments, the output as text, the
//! exit code and contents asserted with the output in the message, key file
//! modes, and `certify`'s usual arguments.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs `tubecert ARGS` (the test's own build of the binary).
pub fn tubecert(args: &[&str]) -> Output {
    run(Command::new(env!("CARGO_BIN_EXE_tubecert")).args(args))
}

/// Runs `command` without `TUBECERT_KEY` from the environment.
fn run(command: &mut Command) -> Output {
    command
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
    exited(tubecert(args), code, args)
}

/// Asserts that the run of `tubecert ARGS` exited with `code`.
fn exited(o: Output, code: i32, args: &[&str]) -> Output {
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
    run(Command::new(env!("CARGO_BIN_EXE_tubecert"))
        .args(args)
        .current_dir(dir))
}

/// The exit code (-1 when a signal ended the run).
pub fn code(o: &Output) -> i32 {
    o.status.code().unwrap_or(-1)
}

/// [`tubecert_in`], asserting the exit code as [`expect`] does.
pub fn expect_in(dir: &Path, code: i32, args: &[&str]) -> Output {
    exited(tubecert_in(dir, args), code, args)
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

/// The arguments `certify SCENARIO --plan PLAN --key KEY -o CERT`, then
/// `flags`.
pub fn certify_args<'a>(
    scenario: &'a str,
    plan: &'a str,
    key: &'a str,
    cert: &'a str,
    flags: &[&'a str],
) -> Vec<&'a str> {
    let base = [
        "certify", scenario, "--plan", plan, "--key", key, "-o", cert,
    ];
    [&base[..], flags].concat()
}

/// `dir/test.key`: the test-only signing key
/// (`certificates/TEST-ONLY-signing-key.pem`) as a user keeps it (mode 0600).
pub fn test_key(dir: &Path) -> PathBuf {
    let k = dir.join("test.key");
    let key = "certificates/TEST-ONLY-signing-key.pem";
    std::fs::copy(Path::new(env!("CARGO_MANIFEST_DIR")).join(key), &k).unwrap();
    set_mode(&k, 0o600);
    k
}

/// Writes `dir/held.toml`: the paper robots
/// (`scenarios/paper-robots-2d.toml`) with a sample period of 0.5 s, far
/// above the sampled-data hint: falsified, with a failing side condition.
pub fn held_scenario(dir: &Path) -> PathBuf {
    let paper = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper-robots-2d.toml");
    let text = std::fs::read_to_string(paper).unwrap().replace(
        "controller = { gain = 1.0 }",
        "controller = { gain = 1.0 }\nsample_period = 0.5",
    );
    let p = dir.join("held.toml");
    std::fs::write(&p, text).unwrap();
    p
}

/// The exit code, standard output and standard error of a run, as text.
pub fn outcome(o: Output) -> (i32, String, String) {
    (
        code(&o),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}
