//! JUnit XML: the one writer behind every `--junit FILE` (`check`,
//! `falsify`, `verify`, `certify`, `gate`).
//!
//! The documents validate against the two published schemas CI tools read,
//! committed as `docs/ci/junit-10.xsd` (Jenkins xunit plugin) and
//! `docs/ci/JUnit.xsd` (Apache Ant, Windy Road); `.ci/run` checks every file
//! it produces with `xmllint --schema`.
//!
//! ```text
//! <testsuites name="tubecert" tests= failures= errors= skipped= time=>
//!   <testsuite name="check/head-on-swap" package="tubecert.check" id="0"
//!              tests= failures= errors= skipped= time="0.412"
//!              timestamp="2025-12-13T00:00:00" hostname="…" file="scenarios/head-on-swap.toml">
//!     <properties><property name="file" value="…"/>…</properties>
//!     <testcase classname="tubecert.check.pair" name="pair/west/east" time="0.000">
//!       <failure type="refuted" message="…">detail</failure>
//!     </testcase>
//!   </testsuite>
//! </testsuites>
//! ```
//!
//! Naming, the same for every command: suite `COMMAND/SUBJECT` (the
//! scenario name, or the certificate file for `verify`), package
//! `tubecert.COMMAND`, classname `tubecert.COMMAND.KIND` (e.g.
//! `tubecert.check.obstacle`, `tubecert.falsify.agent`,
//! `tubecert.gate.side-condition`), name = the obligation id, agent or file.
//!
//! `timestamp` is UTC without a zone designator (the Ant schema forbids
//! one), from `SOURCE_DATE_EPOCH` when set. `time` is seconds with three
//! decimals.
//!
//! Two flavours differ only where the schemas do:
//! - [`Flavor::Jenkins`] (default; what GitHub, GitLab and Jenkins read):
//!   `file` attribute on `<testsuite>`, `<system-out>` inside test cases;
//! - [`Flavor::Ant`]: the strict Ant schema has no `file` attribute and at
//!   most one child per test case, so the file is only a property and test
//!   case output goes to the suite's `<system-out>`.

use std::fmt::Write as _;
use std::path::Path;

/// Which schema the document follows (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum Flavor {
    /// Jenkins xunit `junit-10.xsd` (with `file` attributes).
    #[default]
    Jenkins,
    /// Apache Ant `JUnit.xsd` (strict).
    Ant,
}

/// The result of one test case.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// Passed.
    Passed,
    /// Failed: `kind` is the failure `type` (e.g. `refuted`), `message` one
    /// line, `detail` the element text.
    Failure {
        /// The `type` attribute.
        kind: String,
        /// One line.
        message: String,
        /// Longer text (may be empty).
        detail: String,
    },
    /// Could not be run (unreadable input and the like).
    Error {
        /// The `type` attribute.
        kind: String,
        /// One line.
        message: String,
    },
    /// Not decided (inconclusive).
    Skipped {
        /// Why.
        message: String,
    },
}

/// One `<testcase>`.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    /// `tubecert.COMMAND.KIND`.
    pub classname: String,
    /// The obligation id, agent or file.
    pub name: String,
    /// Seconds.
    pub time: f64,
    /// Its outcome.
    pub outcome: Outcome,
    /// Text for `<system-out>` (may be empty).
    pub output: String,
}

impl Case {
    /// A case of `tubecert.COMMAND.KIND`.
    pub fn new(command: &str, kind: &str, name: &str, outcome: Outcome) -> Case {
        Case {
            classname: format!("tubecert.{command}.{kind}"),
            name: name.to_string(),
            time: 0.0,
            outcome,
            output: String::new(),
        }
    }
}

/// One `<testsuite>`.
#[derive(Debug, Clone, PartialEq)]
pub struct Suite {
    /// The command (`check`, `falsify`, `verify`, `certify`, `gate`).
    pub command: String,
    /// The scenario name or file: the suite is named `COMMAND/SUBJECT`.
    pub subject: String,
    /// The file the cases are about (annotations point there).
    pub file: Option<String>,
    /// Seconds.
    pub time: f64,
    /// `name = value` properties.
    pub properties: Vec<(String, String)>,
    /// The cases.
    pub cases: Vec<Case>,
}

impl Suite {
    /// An empty suite `COMMAND/SUBJECT`.
    pub fn new(command: &str, subject: &str) -> Suite {
        Suite {
            command: command.to_string(),
            subject: subject.to_string(),
            file: None,
            time: 0.0,
            properties: Vec::new(),
            cases: Vec::new(),
        }
    }

    fn count(&self, f: impl Fn(&Outcome) -> bool) -> usize {
        self.cases.iter().filter(|c| f(&c.outcome)).count()
    }
    /// Failed cases.
    pub fn failures(&self) -> usize {
        self.count(|o| matches!(o, Outcome::Failure { .. }))
    }
    /// Errored cases.
    pub fn errors(&self) -> usize {
        self.count(|o| matches!(o, Outcome::Error { .. }))
    }
    /// Skipped cases.
    pub fn skipped(&self) -> usize {
        self.count(|o| matches!(o, Outcome::Skipped { .. }))
    }
}

/// Escapes text for XML attributes and content: control and bidirectional
/// characters by the terminal sanitizer ([`crate::term::sanitize_lines`];
/// line feeds and tabs kept), then XML's escapes
/// ([`crate::text::xml_escape`]). A CI page that shows a name or message
/// shows it as it is, not reordered.
pub fn escape(s: &str) -> String {
    crate::text::xml_escape(&crate::term::sanitize_lines(s))
}

/// A token for schema attributes of type `xs:token` with `minLength 1`:
/// whitespace runs collapsed, `-` if empty.
fn token(s: &str) -> String {
    let t = s.split_whitespace().collect::<Vec<_>>().join(" ");
    if t.is_empty() {
        "-".into()
    } else {
        t
    }
}

fn secs(t: f64) -> String {
    if t.is_finite() && t >= 0.0 {
        format!("{t:.3}")
    } else {
        "0.000".into()
    }
}

/// The timestamp of a report: `SOURCE_DATE_EPOCH` when set and valid, else
/// now; `YYYY-MM-DDTHH:MM:SS` (UTC, no zone designator).
pub fn timestamp_now() -> String {
    let secs = std::env::var("SOURCE_DATE_EPOCH")
        .ok()
        .and_then(|v| v.trim().parse::<u64>().ok())
        .filter(|s| *s <= 253_402_300_799)
        .unwrap_or_else(|| {
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map(|d| d.as_secs())
                .unwrap_or(0)
        });
    let mut s = crate::cert::time::rfc3339_utc(secs);
    s.pop(); // the trailing `Z`
    s
}

/// The host name (`localhost` when it cannot be read).
pub fn hostname() -> String {
    let h = std::env::var("HOSTNAME")
        .ok()
        .or_else(|| std::fs::read_to_string("/proc/sys/kernel/hostname").ok())
        .or_else(|| std::fs::read_to_string("/etc/hostname").ok())
        .unwrap_or_default();
    let h = token(&h);
    if h == "-" {
        "localhost".into()
    } else {
        h
    }
}

/// Renders the document.
pub fn render(suites: &[Suite], flavor: Flavor) -> String {
    let timestamp = timestamp_now();
    let host = escape(&hostname());
    let sum = |f: &dyn Fn(&Suite) -> usize| suites.iter().map(f).sum::<usize>();
    let mut x = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    if flavor == Flavor::Ant {
        // The Ant schema's <testsuites> has no attributes.
        x.push_str("<testsuites>\n");
    } else {
        let _ = writeln!(
            x,
            "<testsuites name=\"tubecert\" tests=\"{}\" failures=\"{}\" errors=\"{}\" time=\"{}\">",
            sum(&|s| s.cases.len()),
            sum(&|s| s.failures()),
            sum(&|s| s.errors()),
            secs(suites.iter().map(|s| s.time).sum())
        );
    }
    for (id, s) in suites.iter().enumerate() {
        let name = escape(&token(&format!("{}/{}", s.command, s.subject)));
        let file = match (&s.file, flavor) {
            (Some(f), Flavor::Jenkins) => format!(" file=\"{}\"", escape(f)),
            _ => String::new(),
        };
        let _ = writeln!(
            x,
            "  <testsuite name=\"{name}\" package=\"tubecert.{}\" id=\"{id}\" tests=\"{}\" failures=\"{}\" errors=\"{}\" skipped=\"{}\" time=\"{}\" timestamp=\"{timestamp}\" hostname=\"{host}\"{file}>",
            escape(&token(&s.command)),
            s.cases.len(),
            s.failures(),
            s.errors(),
            s.skipped(),
            secs(s.time),
        );
        x.push_str("    <properties>\n");
        let file_prop = s.file.iter().map(|f| ("file".to_string(), f.clone()));
        for (k, v) in file_prop.chain(s.properties.iter().cloned()) {
            let _ = writeln!(
                x,
                "      <property name=\"{}\" value=\"{}\"/>",
                escape(&token(&k)),
                escape(&v)
            );
        }
        x.push_str("    </properties>\n");
        let mut suite_out = String::new();
        for c in &s.cases {
            let head = format!(
                "    <testcase classname=\"{}\" name=\"{}\" time=\"{}\"",
                escape(&token(&c.classname)),
                escape(&token(&c.name)),
                secs(c.time)
            );
            let child = match &c.outcome {
                Outcome::Passed => None,
                Outcome::Failure {
                    kind,
                    message,
                    detail,
                } => Some(format!(
                    "<failure type=\"{}\" message=\"{}\">{}</failure>",
                    escape(kind),
                    escape(message),
                    escape(detail)
                )),
                Outcome::Error { kind, message } => Some(format!(
                    "<error type=\"{}\" message=\"{}\"></error>",
                    escape(kind),
                    escape(message)
                )),
                Outcome::Skipped { message } => {
                    Some(format!("<skipped message=\"{}\"/>", escape(message)))
                }
            };
            let out = match flavor {
                Flavor::Jenkins if !c.output.is_empty() => {
                    Some(format!("<system-out>{}</system-out>", escape(&c.output)))
                }
                Flavor::Ant if !c.output.is_empty() => {
                    let _ = writeln!(suite_out, "{}: {}", c.name, c.output);
                    None
                }
                _ => None,
            };
            if child.is_none() && out.is_none() {
                let _ = writeln!(x, "{head}/>");
            } else {
                let _ = writeln!(x, "{head}>");
                for e in child.iter().chain(out.iter()) {
                    let _ = writeln!(x, "      {e}");
                }
                x.push_str("    </testcase>\n");
            }
        }
        if flavor == Flavor::Ant {
            let _ = writeln!(
                x,
                "    <system-out>{}</system-out>\n    <system-err></system-err>",
                escape(&suite_out)
            );
        }
        x.push_str("  </testsuite>\n");
    }
    x.push_str("</testsuites>\n");
    x
}

/// Renders and writes the document to `path` ([`crate::output::write`]).
pub fn write(path: &Path, suites: &[Suite], flavor: Flavor) -> anyhow::Result<()> {
    use anyhow::Context as _;
    crate::output::write(path, render(suites, flavor))
        .with_context(|| format!("writing the JUnit file {}", path.display()))
}

/// The `--junit FILE [--junit-flavor jenkins|ant]` options, shared by every
/// command that writes JUnit.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct JunitArgs {
    /// Also write JUnit XML here (one test case per obligation, side condition or agent).
    #[arg(long, value_name = "FILE")]
    pub junit: Option<std::path::PathBuf>,
    /// Which JUnit schema to follow: jenkins (xunit junit-10.xsd, with `file`
    /// attributes) or ant (strict Apache Ant JUnit.xsd).
    #[arg(long, value_enum, default_value_t)]
    pub junit_flavor: Flavor,
}

impl JunitArgs {
    /// Claims the `--junit` file, if given, among the command's outputs
    /// ([`crate::output::Outputs::claim`]): before any work.
    pub fn claim(
        &self,
        outputs: &mut crate::output::Outputs,
    ) -> Result<(), crate::output::OutputError> {
        match &self.junit {
            Some(p) => outputs.claim("the JUnit file (--junit)", p),
            None => Ok(()),
        }
    }

    /// Writes the suites if `--junit` was given.
    pub fn write(&self, suites: &[Suite]) -> anyhow::Result<()> {
        match &self.junit {
            Some(p) => write(p, suites, self.junit_flavor),
            None => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Vec<Suite> {
        let mut s = Suite::new("check", "a b");
        s.file = Some("scenarios/x&y.toml".into());
        s.time = 1.5;
        s.cases
            .push(Case::new("check", "pair", "pair/a/b", Outcome::Passed));
        let mut c = Case::new(
            "check",
            "obstacle",
            "obstacle/a/p",
            Outcome::Failure {
                kind: "refuted".into(),
                message: "at t = 1 s\n<boom>".into(),
                detail: "x".into(),
            },
        );
        c.output = "note".into();
        s.cases.push(c);
        s.cases.push(Case::new(
            "check",
            "arena",
            "arena/a",
            Outcome::Skipped {
                message: "inconclusive".into(),
            },
        ));
        vec![s]
    }

    #[test]
    fn counts_escapes_and_flavours() {
        let j = render(&sample(), Flavor::Jenkins);
        assert!(j.contains("tests=\"3\" failures=\"1\" errors=\"0\" skipped=\"1\" time=\"1.500\""));
        assert!(j.contains("file=\"scenarios/x&amp;y.toml\""));
        assert!(j.contains("message=\"at t = 1 s&#10;&lt;boom&gt;\""));
        assert!(j.contains("<system-out>note</system-out>"));
        assert!(j.contains("name=\"check/a b\""));
        let a = render(&sample(), Flavor::Ant);
        assert!(
            !a.contains(" file="),
            "the Ant schema has no file attribute"
        );
        assert!(a.contains("<property name=\"file\" value=\"scenarios/x&amp;y.toml\"/>"));
        assert!(a.contains("<system-out>obstacle/a/p: note&#10;</system-out>"));
        assert!(!a.contains("      <system-out>"));
    }

    #[test]
    fn timestamp_has_no_zone() {
        let t = timestamp_now();
        assert_eq!(t.len(), 19, "{t}");
        assert!(!t.ends_with('Z'));
    }

    #[test]
    fn control_and_bidirectional_characters_are_escaped() {
        // The terminal sanitizer's visible escapes, then XML's; what XML
        // cannot carry at all becomes U+FFFD.
        assert_eq!(
            escape("a\u{1}b\u{fffe}\u{202e}c\r"),
            "a\\u{1}b\u{fffd}\\u{202e}c\\u{d}"
        );
        let mut s = Suite::new("gate", "evil\u{202e}name");
        s.cases.push(Case::new(
            "gate",
            "plan",
            "plan/negotiation",
            Outcome::Failure {
                kind: "stalemate".into(),
                message: "x\u{2066}y".into(),
                detail: "line 1\nline\u{9b}2".into(),
            },
        ));
        let j = render(&[s], Flavor::Jenkins);
        assert!(!j.chars().any(crate::term::is_unsafe_in_lines), "{j}");
        assert!(j.contains("evil\\u{202e}name"), "{j}");
        assert!(j.contains("line 1&#10;line\\u{9b}2"), "{j}");
    }
}
