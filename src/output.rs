//! Writing output files so that nothing is lost: the one route by which every
//! command (`plan`, `gen`, `import`, `check`, `falsify`, `certify`, `gate`,
//! `attest`, `extract`, `verify`, `report`, `demo`) writes a file.
//!
//! A command first names its inputs ([`Outputs::input`]: the scenario, the
//! plan, the certificate, the secret key, …) and then claims each output
//! ([`Outputs::claim`]) before doing any work. A claim is refused, with a
//! named [`OutputError`] (exit 2), when the output
//!
//! - is the same file as one of the inputs: compared by device and inode
//!   (the output's own directory entry against the input's file and the
//!   input's own entry), never by the spelling of the path, so `./k.key`,
//!   `dir/../k.key` and a hard link are caught alike;
//! - is the same file as another output of the same command (`certify -o X
//!   --junit X`); an output that does not exist yet is identified by its
//!   nearest existing ancestor directory and the rest of its path;
//! - is an existing secret key (a PEM `PRIVATE KEY` file): only `tubecert
//!   keygen --force` replaces key files;
//! - is a directory, a read-only file, or lies in a directory that does not
//!   exist or cannot be written (tried with a temporary file);
//! - is `-`: outputs are files, never standard output (`plan -o -` would
//!   otherwise write a file named `-`).
//!
//! [`write`] then writes the bytes to a new temporary file in the output's
//! directory, syncs it and renames it over the output, so a failed or
//! interrupted run leaves the old file or the new one, never a truncated
//! one (a killed run may leave a `.NAME.*.tmp` file beside it). The file
//! takes the mode of the file it replaces, or `0666` less the umask.
//!
//! **Devices and pipes.** An output that is a character device or a named
//! pipe, or a symlink to one (`-o /dev/null`, `-o /dev/stdout`), is
//! written where it is, never replaced; a block device or a socket is
//! refused.
//!
//! **Symlinks.** An output path that is a symbolic link is replaced by the
//! new file, as `keygen --force` replaces its key files: the link's target is
//! never written (README, "Outputs").

use std::path::{Component, Path, PathBuf};

/// Why an output cannot be written.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// The output is one of the command's inputs.
    #[error("refusing to write {what} to {path}: it is {input}{input_path}; an output never replaces an input")]
    IsInput {
        /// What the output is (`the certificate (-o)`).
        what: String,
        /// The output path as given.
        path: String,
        /// What the input is (`the secret key (--key)`).
        input: String,
        /// ` (PATH)`: the input's path where it is spelt otherwise, else empty.
        input_path: String,
    },
    /// Two outputs of one command name the same file.
    #[error("refusing to write {what} to {path}: it is the same file as {other}{other_path}")]
    SameOutput {
        /// The later output.
        what: String,
        /// Its path as given.
        path: String,
        /// The earlier output.
        other: String,
        /// ` (PATH)` where it is spelt otherwise, else empty.
        other_path: String,
    },
    /// The output is an existing secret key.
    #[error("refusing to write {what} to {path}: it holds a secret key (only `tubecert keygen --force` replaces key files)")]
    SecretKey {
        /// What the output is.
        what: String,
        /// The path as given.
        path: String,
    },
    /// The output cannot be written (a directory, read-only, no directory).
    #[error("cannot write {what} to {path}: {reason}")]
    Unwritable {
        /// What the output is.
        what: String,
        /// The path as given.
        path: String,
        /// Why.
        reason: String,
    },
    /// Writing failed.
    #[error("writing {path}: {source}")]
    Io {
        /// The path as given.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
}

/// A file's identity: device and inode (on unix; elsewhere the absolute
/// path, which is the best a portable program can do).
#[derive(Debug, Clone, PartialEq, Eq)]
enum FileId {
    #[cfg(unix)]
    Inode(u64, u64),
    #[cfg(not(unix))]
    Path(PathBuf),
}

impl FileId {
    #[cfg(unix)]
    fn of(meta: &std::fs::Metadata, _path: &Path) -> FileId {
        use std::os::unix::fs::MetadataExt as _;
        FileId::Inode(meta.dev(), meta.ino())
    }
    #[cfg(not(unix))]
    fn of(_meta: &std::fs::Metadata, path: &Path) -> FileId {
        FileId::Path(std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf()))
    }
}

/// Where an output will be: the identity of its own directory entry if it
/// exists, else that of its nearest existing ancestor and the path below it.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Place {
    Exists(FileId),
    Below(FileId, Vec<std::ffi::OsString>),
    /// Not even an ancestor could be read: the path as given.
    Unknown(PathBuf),
}

fn place(path: &Path) -> Place {
    if let Ok(meta) = std::fs::symlink_metadata(path) {
        return Place::Exists(FileId::of(&meta, path));
    }
    let absolute = if path.is_absolute() {
        path.to_path_buf()
    } else {
        match std::env::current_dir() {
            Ok(d) => d.join(path),
            Err(_) => return Place::Unknown(path.to_path_buf()),
        }
    };
    // Lexically normalised below the nearest existing ancestor: the rest
    // does not exist, so `..` in it cannot pass through a symlink.
    let mut rest = Vec::new();
    let mut at = absolute.as_path();
    loop {
        if let Ok(meta) = std::fs::metadata(at) {
            let mut parts: Vec<std::ffi::OsString> = Vec::new();
            for c in rest.iter().rev() {
                match c {
                    Component::ParentDir => {
                        parts.pop();
                    }
                    Component::Normal(n) => parts.push(n.to_os_string()),
                    _ => {}
                }
            }
            return Place::Below(FileId::of(&meta, at), parts);
        }
        match (at.parent(), at.components().next_back()) {
            (Some(parent), Some(c)) => {
                rest.push(c);
                at = parent;
            }
            _ => return Place::Unknown(path.to_path_buf()),
        }
    }
}

/// One input: what it is, its path, and the identities of its file and of
/// its own directory entry (they differ when the path is a symlink).
#[derive(Debug)]
struct Input {
    what: String,
    path: PathBuf,
    ids: Vec<FileId>,
}

/// The inputs and outputs of one command (see the module documentation).
#[derive(Debug, Default)]
pub struct Outputs {
    inputs: Vec<Input>,
    outputs: Vec<(String, PathBuf, Place)>,
}

impl Outputs {
    /// No inputs, no outputs yet.
    pub fn new() -> Outputs {
        Outputs::default()
    }

    /// Names an input file (`-`, standard input, is no file); one that does
    /// not exist cannot be overwritten and is left out.
    pub fn input(&mut self, what: &str, path: &Path) -> &mut Outputs {
        if path.as_os_str() == "-" {
            return self;
        }
        let mut ids = Vec::new();
        for meta in [std::fs::metadata(path), std::fs::symlink_metadata(path)]
            .into_iter()
            .flatten()
        {
            let id = FileId::of(&meta, path);
            if !ids.contains(&id) {
                ids.push(id);
            }
        }
        if !ids.is_empty() {
            self.inputs.push(Input {
                what: what.to_string(),
                path: path.to_path_buf(),
                ids,
            });
        }
        self
    }

    /// Claims `path` as the output `what` (`the plan (-o)`): refused if it
    /// is an input, another output, a secret key, or cannot be written.
    pub fn claim(&mut self, what: &str, path: &Path) -> Result<(), OutputError> {
        let shown = path.display().to_string();
        let unwritable = |reason: String| OutputError::Unwritable {
            what: what.to_string(),
            path: shown.clone(),
            reason,
        };
        if path.as_os_str() == "-" {
            // `-o -` would write a file named `-`: no command writes its
            // files to standard output (machine output is `--format json`).
            return Err(unwritable(
                "`-` is not a file name here: outputs are files (standard output carries the summary, or `--format json`)"
                    .into(),
            ));
        }
        let here = place(path);
        if let Place::Exists(id) = &here {
            if let Some(i) = self.inputs.iter().find(|i| i.ids.contains(id)) {
                return Err(OutputError::IsInput {
                    what: what.to_string(),
                    input: i.what.clone(),
                    input_path: spelt_otherwise(&i.path, path),
                    path: shown,
                });
            }
        }
        if let Some((other, other_path, _)) = self.outputs.iter().find(|(_, _, p)| *p == here) {
            return Err(OutputError::SameOutput {
                what: what.to_string(),
                other: other.clone(),
                other_path: spelt_otherwise(other_path, path),
                path: shown,
            });
        }
        if let Ok(meta) = std::fs::symlink_metadata(path) {
            if meta.is_dir() {
                return Err(unwritable("it is a directory".into()));
            }
            if meta.is_file() {
                if meta.permissions().readonly() {
                    return Err(unwritable("the file is read-only".into()));
                }
                if holds_secret_key(path) {
                    return Err(OutputError::SecretKey {
                        what: what.to_string(),
                        path: shown,
                    });
                }
            }
        }
        if let Some(special) = special_file(path) {
            // Written where it is ([`write_with`]): the directory is not used.
            if !written_in_place(special) {
                return Err(unwritable(format!(
                    "it is {special}; outputs are files, character devices or named pipes"
                )));
            }
            self.outputs
                .push((what.to_string(), path.to_path_buf(), here));
            return Ok(());
        }
        let dir = directory_of(path);
        match std::fs::metadata(&dir) {
            Ok(m) if m.is_dir() => {}
            Ok(_) => return Err(unwritable(format!("{} is not a directory", dir.display()))),
            Err(e) => return Err(unwritable(format!("directory {}: {e}", dir.display()))),
        }
        // A temporary file, removed when dropped: can the directory take one?
        tempfile::Builder::new()
            .prefix(".tubecert-probe.")
            .tempfile_in(&dir)
            .map_err(|e| unwritable(format!("directory {}: {e}", dir.display())))?;
        self.outputs
            .push((what.to_string(), path.to_path_buf(), here));
        Ok(())
    }
}

/// ` (OTHER)` if `other` is spelt otherwise than `path`, else empty.
fn spelt_otherwise(other: &Path, path: &Path) -> String {
    if other == path {
        String::new()
    } else {
        format!(" ({})", other.display())
    }
}

/// The directory a file `path` is written in (`.` for a bare name).
fn directory_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Whether the regular file at `path` begins like a PEM secret key (its
/// first 4 KiB name a `PRIVATE KEY`).
fn holds_secret_key(path: &Path) -> bool {
    use std::io::Read as _;
    let mut head = Vec::new();
    let read = std::fs::File::open(path).and_then(|f| f.take(4096).read_to_end(&mut head));
    read.is_ok()
        && head
            .windows(b"PRIVATE KEY-----".len())
            .any(|w| w == b"PRIVATE KEY-----")
}

/// Writes `bytes` to `path` atomically (see [`write_with`]).
pub fn write(path: &Path, bytes: impl AsRef<[u8]>) -> Result<(), OutputError> {
    write_with(path, |w| w.write_all(bytes.as_ref()))
}

/// Writes what `fill` writes to `path` atomically: into a temporary file in
/// the same directory (buffered), synced, renamed over `path` (a symlink
/// there is replaced, its target untouched). The file takes the mode of the
/// regular file it replaces, or `0666` less the umask. If `fill` fails, the
/// temporary file is removed and `path` is left as it was.
pub fn write_with(
    path: &Path,
    fill: impl FnOnce(&mut dyn std::io::Write) -> std::io::Result<()>,
) -> Result<(), OutputError> {
    use std::io::Write as _;
    let io = |source| OutputError::Io {
        path: path.display().to_string(),
        source,
    };
    if let Some(special) = special_file(path) {
        return write_in_place(path, special, fill).map_err(io);
    }
    let dir = directory_of(path);
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let prefix = format!(".{name}.");
    let mut builder = tempfile::Builder::new();
    builder.prefix(&prefix).suffix(".tmp");
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt as _;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    let mut tmp = builder.tempfile_in(&dir).map_err(io)?;
    {
        let mut buffered = std::io::BufWriter::new(tmp.as_file_mut());
        fill(&mut buffered).map_err(io)?;
        buffered.flush().map_err(io)?;
    }
    if let Ok(old) = std::fs::symlink_metadata(path) {
        if old.is_file() {
            tmp.as_file()
                .set_permissions(old.permissions())
                .map_err(io)?;
        }
    }
    tmp.as_file().sync_all().map_err(io)?;
    tmp.persist(path).map_err(|e| io(e.error))?;
    Ok(())
}

/// What kind of special file `path` is, when it is neither a regular file
/// nor a directory (`/dev/null`, a named pipe), or a symlink to a character
/// device or a named pipe (`/dev/stdout`, `/dev/fd/1`). A symlink to
/// anything else is no special file: it is replaced ([`write_with`]).
fn special_file(path: &Path) -> Option<&'static str> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt as _;
        let mut t = std::fs::symlink_metadata(path).ok()?.file_type();
        if t.is_symlink() {
            t = std::fs::metadata(path).ok()?.file_type();
            if !(t.is_char_device() || t.is_fifo()) {
                return None;
            }
        }
        [
            (t.is_char_device(), "a character device"),
            (t.is_fifo(), "a named pipe"),
            (t.is_block_device(), "a block device"),
            (t.is_socket(), "a socket"),
        ]
        .into_iter()
        .find_map(|(is, what)| is.then_some(what))
    }
    #[cfg(not(unix))]
    {
        let _ = path;
        None
    }
}

/// Whether a special file of [`special_file`]'s kind is written where it
/// is (a character device, a named pipe), rather than refused.
fn written_in_place(special: &str) -> bool {
    matches!(special, "a character device" | "a named pipe")
}

/// Writes to a character device or a named pipe where it is (renaming a
/// file over `/dev/null` would replace the device); a block device or a
/// socket is refused.
fn write_in_place(
    path: &Path,
    special: &str,
    fill: impl FnOnce(&mut dyn std::io::Write) -> std::io::Result<()>,
) -> std::io::Result<()> {
    use std::io::Write as _;
    if !written_in_place(special) {
        return Err(std::io::Error::other(format!(
            "it is {special}; outputs are files, character devices or named pipes"
        )));
    }
    let file = std::fs::OpenOptions::new().write(true).open(path)?;
    let mut buffered = std::io::BufWriter::new(file);
    fill(&mut buffered)?;
    buffered.flush()
}

/// Creates `dir` and its parents (for outputs written into a directory).
pub fn create_dir(dir: &Path) -> Result<(), OutputError> {
    std::fs::create_dir_all(dir).map_err(|source| OutputError::Io {
        path: dir.display().to_string(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("tubecert-output-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn an_input_is_refused_however_it_is_spelt() {
        let d = scratch("input");
        let key = d.join("k.key");
        std::fs::write(&key, "data").unwrap();
        std::fs::create_dir_all(d.join("sub")).unwrap();
        let mut o = Outputs::new();
        o.input("the secret key (--key)", &key);
        for spelling in [key.clone(), d.join("sub/../k.key"), d.join("./k.key")] {
            let e = o.claim("the certificate (-o)", &spelling).unwrap_err();
            assert!(matches!(e, OutputError::IsInput { .. }), "{e}");
            assert!(e.to_string().contains("the secret key (--key)"), "{e}");
        }
        #[cfg(unix)]
        {
            std::fs::hard_link(&key, d.join("hard")).unwrap();
            assert!(matches!(
                o.claim("x", &d.join("hard")),
                Err(OutputError::IsInput { .. })
            ));
        }
        assert_eq!(std::fs::read_to_string(&key).unwrap(), "data");
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn two_outputs_of_one_file_are_refused_before_either_exists() {
        let d = scratch("outputs");
        std::fs::create_dir_all(d.join("a")).unwrap();
        let mut o = Outputs::new();
        o.claim("the certificate (-o)", &d.join("c.json")).unwrap();
        let e = o
            .claim("the JUnit file", &d.join("a/../c.json"))
            .unwrap_err();
        assert!(matches!(e, OutputError::SameOutput { .. }), "{e}");
        o.claim("another", &d.join("a/c.json")).unwrap();
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn a_secret_key_a_directory_and_a_missing_directory_are_refused() {
        let d = scratch("refusals");
        let key = d.join("other.key");
        std::fs::write(
            &key,
            "-----BEGIN PRIVATE KEY-----\nMC4=\n-----END PRIVATE KEY-----\n",
        )
        .unwrap();
        let mut o = Outputs::new();
        assert!(matches!(
            o.claim("x", &key),
            Err(OutputError::SecretKey { .. })
        ));
        assert!(matches!(
            o.claim("x", &d),
            Err(OutputError::Unwritable { .. })
        ));
        assert!(matches!(
            o.claim("x", &d.join("no/such/dir.json")),
            Err(OutputError::Unwritable { .. })
        ));
        let _ = std::fs::remove_dir_all(&d);
    }

    #[cfg(unix)]
    #[test]
    fn a_named_pipe_is_written_where_it_is_never_replaced() {
        use std::os::unix::fs::FileTypeExt as _;
        let d = scratch("fifo");
        let fifo = d.join("out.fifo");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        if !made.is_ok_and(|s| s.success()) {
            return; // no mkfifo here: nothing to test
        }
        let reader = {
            let fifo = fifo.clone();
            std::thread::spawn(move || std::fs::read(fifo).unwrap())
        };
        let mut o = Outputs::new();
        o.claim("the plan (-o)", &fifo).unwrap();
        write(&fifo, b"through the pipe").unwrap();
        // Checked before the reader is joined: a replaced pipe would keep
        // the reader waiting.
        let t = std::fs::symlink_metadata(&fifo).unwrap().file_type();
        assert!(t.is_fifo(), "the pipe was replaced by a {t:?}");
        assert_eq!(reader.join().unwrap(), b"through the pipe");
        assert_eq!(special_file(&fifo), Some("a named pipe"));
        std::os::unix::fs::symlink(&fifo, d.join("link")).unwrap();
        assert_eq!(special_file(&d.join("link")), Some("a named pipe"));
        std::fs::write(d.join("file"), "x").unwrap();
        std::os::unix::fs::symlink(d.join("file"), d.join("to-file")).unwrap();
        assert_eq!(special_file(&d.join("to-file")), None);
        assert_eq!(special_file(&d), None);
        assert!(!written_in_place("a block device") && !written_in_place("a socket"));
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn writing_replaces_whole_files_and_symlinks_never_their_targets() {
        let d = scratch("write");
        let out = d.join("o.txt");
        write(&out, "first").unwrap();
        write(&out, "second").unwrap();
        assert_eq!(std::fs::read_to_string(&out).unwrap(), "second");
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt as _;
            std::fs::set_permissions(&out, std::fs::Permissions::from_mode(0o640)).unwrap();
            write(&out, "third").unwrap();
            let mode = std::fs::metadata(&out).unwrap().permissions().mode() & 0o777;
            assert_eq!(mode, 0o640, "the replaced file's mode is kept");
            let victim = d.join("victim.txt");
            std::fs::write(&victim, "precious").unwrap();
            let link = d.join("link.html");
            std::os::unix::fs::symlink(&victim, &link).unwrap();
            let mut o = Outputs::new();
            o.claim("the report (-o)", &link).unwrap();
            write(&link, "<html>").unwrap();
            assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
            assert!(std::fs::symlink_metadata(&link).unwrap().is_file());
        }
        let left: Vec<_> = std::fs::read_dir(&d)
            .unwrap()
            .flatten()
            .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
            .collect();
        assert!(left.is_empty(), "no temporary file is left behind");
        let _ = std::fs::remove_dir_all(&d);
    }
}
