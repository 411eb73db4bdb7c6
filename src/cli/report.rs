//! `tubecert report CERT.json --pubkey PUB.pem -o REPORT.html [--format html|md]`
//!
//! Verifies, then renders. The certificate is first verified exactly as
//! `tubecert verify` does (signature by a given key only, hashes, side
//! conditions, consistency, every witness re-checked; `--full` and the
//! policy flags `--policy`, `--scenario`, `--scenario-sha256`,
//! `--signer-key-id`, `--min-cases-per-agent`, `--require-adversary`,
//! `--require-default-settings` as for `verify`), and the report opens with
//! the result: one banner for each of certified, refuted, falsified,
//! inconclusive and conditions-fail ([`crate::report::Verification`]).
//!
//! A certificate that does not verify is **refused**: exit 1, the reason on
//! standard error (`NOT VERIFIED [code]: …`), no report written. With
//! `--render-unverified` it is rendered anyway, under a red "NOT VERIFIED:
//! reason" banner at the top and under every heading, and the exit status is
//! still 1. Without `--pubkey` nothing can be verified: the command is a
//! usage error (exit 2) unless `--render-unverified` is given, when the
//! report is rendered as NOT VERIFIED ("no public key given").
//!
//! Formats: `--format md` writes the Markdown summary (for a pull-request
//! comment or `$GITHUB_STEP_SUMMARY`); its figures are images from
//! `--figure-base-url URL` (the SVG files `<stem>-arena-xy.svg`, … are
//! written next to the Markdown file, to be published there), or links to
//! the HTML report's anchors with `--html-link URL`, or, with neither, a
//! sentence pointing to the HTML report; both addresses must be absolute
//! (`https://…`), since a relative link is broken where the Markdown is
//! read. Without `--format`, the output's extension decides: `.md` /
//! `.markdown` Markdown, `.html` / `.htm` HTML, anything else (`-o x.txt`)
//! is refused with exit 2 rather than guessed.
//!
//! Exit: `0` a verified certificate's report was written (whatever its
//! verdict: the banner says it); `1` the certificate did not verify
//! (refused, or rendered with `--render-unverified`); `2` usage, unreadable
//! input or I/O errors.

use std::path::{Path, PathBuf};

use anyhow::Context as _;

use super::verify::{Checks, Outcome};
use super::Exit;
use crate::report::{self, Verification};
use crate::term::{errln, outln};

/// The report's format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ReportFormat {
    /// One self-contained HTML file with inline SVG figures.
    Html,
    /// A Markdown summary for pull-request comments and job summaries.
    Md,
}

/// Arguments of `report`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The certificate (`tubecert-certificate/v2` or `/v1` JSON).
    pub certificate: PathBuf,
    /// Trusted public keys (SPKI PEM): the certificate is verified against
    /// these only before it is rendered.
    #[arg(long = "pubkey", num_args = 1..)]
    pub pubkeys: Vec<PathBuf>,
    /// Render a certificate that does not verify (or without --pubkey)
    /// under a red NOT VERIFIED banner on every section, instead of
    /// refusing it; the exit status is still 1.
    #[arg(long)]
    pub render_unverified: bool,
    /// Output file.
    #[arg(short = 'o', long = "output")]
    pub output: PathBuf,
    /// Output format (default: md if the output ends in `.md`, else html).
    #[arg(long, value_enum)]
    pub format: Option<ReportFormat>,
    /// Markdown only: show the figures as images from this absolute base
    /// address (`URL/<stem>-arena-xy.svg`); the SVG files are written next
    /// to the Markdown file, to be published there.
    #[arg(long, value_name = "URL")]
    pub figure_base_url: Option<String>,
    /// Markdown only: link the figures to `URL#fig-...` anchors of the HTML
    /// report at this absolute address.
    #[arg(long, value_name = "URL")]
    pub html_link: Option<String>,
    /// Verification flags, as for `verify`.
    #[command(flatten)]
    pub checks: Checks,
    /// Print nothing on success.
    #[arg(long)]
    pub quiet: bool,
    /// Threads of the verification and the figures.
    #[command(flatten)]
    pub threads: super::threads::Threads,
}

/// The certificate's bytes, at most `MAX_JSON_BYTES` read (a device or a
/// growing file is cut off there, not read to its end).
fn read_certificate(path: &Path) -> anyhow::Result<Vec<u8>> {
    Ok(crate::input::read_bytes(
        path,
        crate::json::MAX_JSON_BYTES as u64,
    )?)
}

/// Whether `url` is an absolute web address (`http://` or `https://` and
/// a host), the only kind that works in a PR comment or a job summary.
fn absolute_url(url: &str) -> bool {
    let lower = url.to_ascii_lowercase();
    ["https://", "http://"].iter().any(|p| {
        lower
            .strip_prefix(p)
            .is_some_and(|rest| !rest.is_empty() && !rest.starts_with('/'))
    }) && !url.chars().any(|c| c.is_whitespace() || c.is_control())
}

/// What verification says about `text`, and whether the report may be
/// rendered; `Err` for usage and input errors (exit 2).
fn verification(args: &Args, text: &str) -> anyhow::Result<Verification> {
    if args.pubkeys.is_empty() {
        if !args.render_unverified {
            anyhow::bail!(
                "report verifies the certificate before it renders it: give --pubkey PUB.pem (the policy flags of verify apply too), or --render-unverified to render it under a NOT VERIFIED banner"
            );
        }
        return Ok(Verification::not_verified("no public key given"));
    }
    let mut policy = super::verify::policy_of(&args.checks)?;
    let mut keys = Vec::with_capacity(args.pubkeys.len());
    for p in &args.pubkeys {
        keys.push(crate::cert::keys::read_public_key(p).context("reading a --pubkey")?);
    }
    policy.resolve_signer(&keys);
    let described = if policy.is_empty() {
        "no policy given (tubecert verify prints what the signer chose)".to_string()
    } else {
        "the given policy is met".to_string()
    };
    Ok(
        match super::verify::verify_one(text, &keys, args.checks.full, &policy) {
            Outcome::Verified(v, _) => Verification::verified(&v, &described),
            Outcome::Rejected(r) => Verification::rejected(&r),
            Outcome::Envelope(r) => Verification::not_verified(&format!("[{}] {r}", r.code())),
            Outcome::Unreadable(e) => Verification::not_verified(&e),
        },
    )
}

/// Verifies, then writes the report.
/// Writes the report (on `--threads` threads).
pub fn run(args: Args) -> anyhow::Result<Exit> {
    args.threads.run(|| run_on_threads(args))
}

fn run_on_threads(args: Args) -> anyhow::Result<Exit> {
    let mut outputs = crate::output::Outputs::new();
    outputs.input("the certificate", &args.certificate);
    for p in &args.pubkeys {
        outputs.input("a public key (--pubkey)", p);
    }
    args.checks.inputs(&mut outputs);
    outputs.claim("the report (-o)", &args.output)?;
    let bytes = match read_certificate(&args.certificate) {
        Ok(b) => b,
        Err(e) => return super::refuse(format_args!("tubecert: {e:#}")),
    };
    // Strict JSON (size, depth, duplicate keys), checked without a tree; the
    // report then reads the text itself ([`report`]'s view).
    let cert = match crate::json::check_strict_bytes(&bytes)
        .with_context(|| format!("reading {}", args.certificate.display()))
    {
        Ok(text) => text,
        Err(e) => return super::refuse(format_args!("tubecert: {e:#}")),
    };
    let ext = args
        .output
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    let format = match (args.format, ext.as_deref()) {
        (Some(f), _) => f,
        (None, Some("md" | "markdown")) => ReportFormat::Md,
        (None, Some("html" | "htm")) => ReportFormat::Html,
        (None, other) => {
            return super::refuse(format_args!(
                "tubecert report: cannot tell the format from {} ({}): name it .html or .md, or give --format html|md",
                args.output.display(),
                other.map_or("no extension".to_string(), |e| format!("extension .{e}"))
            ));
        }
    };
    for (flag, url) in [
        ("--figure-base-url", &args.figure_base_url),
        ("--html-link", &args.html_link),
    ] {
        if let Some(u) = url {
            if format != ReportFormat::Md {
                eprintln!("tubecert report: {flag} is for --format md only");
                return Ok(Exit::BadInput);
            }
            if !absolute_url(u) {
                eprintln!(
                    "tubecert report: {flag} {}: give an absolute address (https://…): a relative link is broken in a pull-request comment or a job summary",
                    crate::term::sanitize(u)
                );
                return Ok(Exit::BadInput);
            }
        }
    }
    let verification = match verification(&args, cert) {
        Ok(v) => v,
        Err(e) => {
            eprintln!("tubecert report: {e:#}");
            return Ok(Exit::BadInput);
        }
    };
    let file = crate::term::sanitize(&args.certificate.display().to_string());
    if verification.code.as_deref() == Some("bad-format") {
        // Not a certificate at all (another format): an input error.
        eprintln!(
            "tubecert: {file}: not a tubecert certificate: {}",
            crate::term::sanitize(verification.reason.as_deref().unwrap_or_default())
        );
        return Ok(Exit::BadInput);
    }
    if !verification.is_verified() && !args.render_unverified {
        eprintln!(
            "tubecert report: {file}: {}; no report written (--render-unverified renders it under a NOT VERIFIED banner)",
            crate::term::sanitize(&verification.headline())
        );
        return Ok(Exit::Failed);
    }
    let result = match format {
        ReportFormat::Html => {
            report::render_html_checked(cert, &verification).map(|html| (html, Vec::new()))
        }
        ReportFormat::Md => {
            let stem = args
                .output
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "report".into());
            let options = report::MarkdownOptions {
                figure_stem: stem,
                html_link: args.html_link.clone(),
                figure_base_url: args.figure_base_url.clone(),
            };
            report::render_markdown_checked(cert, &verification, &options)
                .map(|r| (r.text, r.figures))
        }
    };
    let (text, figures) = match result {
        Ok(x) => x,
        Err(e) => return super::refuse(format_args!("tubecert: {file}: {e}")),
    };
    let dir = args
        .output
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default();
    // Every figure is claimed before anything is written.
    for f in &figures {
        outputs.claim("a figure of the report", &dir.join(&f.file_name))?;
    }
    let mut written = vec![args.output.display().to_string()];
    let outcome = crate::output::write(&args.output, &text).and_then(|()| {
        for f in &figures {
            let p = dir.join(&f.file_name);
            crate::output::write(&p, &f.svg)?;
            written.push(p.display().to_string());
        }
        Ok(())
    });
    if let Err(e) = outcome {
        return super::refuse(format_args!("tubecert: {e:#}"));
    }
    if !verification.is_verified() {
        errln!(
            "tubecert report: {file}: {}; rendered under a NOT VERIFIED banner",
            verification.headline()
        );
        if !args.quiet {
            outln!("wrote {}", written.join(", "));
        }
        return Ok(Exit::Failed);
    }
    if !args.quiet {
        outln!(
            "{}; wrote {}",
            verification.standing.headline(),
            written.join(", ")
        );
    }
    Ok(Exit::Ok)
}
