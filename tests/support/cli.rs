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

/// Writes `dir/NAME` with `contents` and returns its path.
pub fn write_file(dir: &Path, name: &str, contents: impl AsRef<[u8]>) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, contents).unwrap();
    p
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
    contains_all(&text(o), parts);
}

/// Asserts that `text` (say, a file a command wrote) contains every one of
/// `parts` (the message gives the whole text).
pub fn contains_all(text: &str, parts: &[&str]) {
    for p in parts {
        assert!(text.contains(p), "{p:?} is not in: {text}");
    }
}

/// Asserts that the file at `path` (say, a JUnit file a command wrote)
/// contains every one of `parts`.
pub fn file_contains_all(path: &Path, parts: &[&str]) {
    contains_all(&std::fs::read_to_string(path).unwrap(), parts);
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

/// Writes `dir/NAME`: the shipped `scenarios/SHIPPED` with `from` replaced
/// by `to` (asserted to apply).
pub fn edited_shipped(dir: &Path, shipped: &str, from: &str, to: &str, name: &str) -> PathBuf {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(shipped);
    let text = std::fs::read_to_string(path).unwrap();
    let edited = text.replace(from, to);
    assert_ne!(edited, text, "the edit of {shipped} applies");
    let p = dir.join(name);
    std::fs::write(&p, edited).unwrap();
    p
}

/// Writes `dir/blocked.toml`: CI's blocked corridor, the shipped
/// `scenarios/stalemate-corridor.toml` with `parker` starting inside the
/// corridor `through` must cross, so that no method can plan it.
pub fn blocked_corridor(dir: &Path) -> PathBuf {
    edited_shipped(
        dir,
        "stalemate-corridor.toml",
        "start  = { lo = [9.0, 0.25], hi = [9.5, 0.75] }",
        "start  = { lo = [3.25, 1.25], hi = [3.75, 1.75] }",
        "blocked.toml",
    )
}

/// Writes `dir/held.toml`: the paper robots
/// (`scenarios/paper-robots-2d.toml`) with a sample period of 0.5 s, far
/// above the sampled-data hint: falsified, with a failing side condition.
pub fn held_scenario(dir: &Path) -> PathBuf {
    edited_shipped(
        dir,
        "paper-robots-2d.toml",
        "controller = { gain = 1.0 }",
        "controller = { gain = 1.0 }\nsample_period = 0.5",
        "held.toml",
    )
}

/// The exit code and `read`'s bytes of each of `runs` (a tag and the run's
/// output, made one at a time: `read` sees each run before the next is
/// made): all equal, and the first returned. `read`
/// gets the run's tag (to find what it wrote).
pub fn same_outcome(
    what: &str,
    runs: impl IntoIterator<Item = (String, Output)>,
    read: impl Fn(&Output, &str) -> Vec<u8>,
) -> (i32, Vec<u8>) {
    let mut first: Option<(String, i32, Vec<u8>)> = None;
    for (tag, o) in runs {
        let (c, bytes) = (code(&o), read(&o, &tag));
        match &first {
            None => first = Some((tag, c, bytes)),
            Some((t0, c0, b0)) => {
                assert_eq!(
                    *c0,
                    c,
                    "{what}: exit code, {tag} against {t0}: {}",
                    text(&o)
                );
                assert!(*b0 == bytes, "{what}: {tag} differs from {t0}");
            }
        }
    }
    let (_, c, bytes) = first.expect("at least one run");
    (c, bytes)
}

/// The exit code, standard output and standard error of a run, as text.
pub fn outcome(o: Output) -> (i32, String, String) {
    (
        code(&o),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}
