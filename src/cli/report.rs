//! `tubecert report CERT.json -o REPORT.html [--format html|md] [--html-link URL]`
//!
//! Writes the auditor report of a certificate ([`crate::report`]). With
//! `--format md` it writes the Markdown summary to `-o` and, next to it, the
//! SVG figures it links (`<stem>-arena-xy.svg`, ...); with `--html-link URL`
//! the Markdown links to the anchors of the HTML report at `URL` instead and
//! no figure files are written. Without `--format`, the output's extension
//! decides: `.md` / `.markdown` Markdown, `.html` / `.htm` HTML, anything
//! else (`-o x.txt`) is refused with exit 2 rather than guessed. The report presents and verifies nothing; exit 0
//! when it was written, 2 for unreadable input or I/O errors.

use std::path::{Path, PathBuf};

use anyhow::Context as _;

use super::Exit;
use crate::report;
use crate::term::{errln, outln};

/// The report's format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ReportFormat {
    /// One self-contained HTML file with inline SVG figures.
    Html,
    /// A Markdown summary for pull-request comments, plus the SVG figures it links.
    Md,
}

/// Arguments of `report`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The certificate (`tubecert-certificate/v2` or `/v1` JSON).
    pub certificate: PathBuf,
    /// Output file.
    #[arg(short = 'o', long = "output")]
    pub output: PathBuf,
    /// Output format (default: md if the output ends in `.md`, else html).
    #[arg(long, value_enum)]
    pub format: Option<ReportFormat>,
    /// Markdown only: link figures to `URL#fig-...` anchors of the HTML report
    /// instead of writing SVG files next to the Markdown file.
    #[arg(long, value_name = "URL")]
    pub html_link: Option<String>,
    /// Print nothing on success.
    #[arg(long)]
    pub quiet: bool,
}

/// The certificate's bytes, at most `MAX_JSON_BYTES` read (a device or a
/// growing file is cut off there, not read to its end).
fn read_certificate(path: &Path) -> anyhow::Result<Vec<u8>> {
    Ok(crate::input::read_bytes(
        path,
        crate::json::MAX_JSON_BYTES as u64,
    )?)
}

/// Writes the report.
pub fn run(args: Args) -> anyhow::Result<Exit> {
    let mut outputs = crate::output::Outputs::new();
    outputs.input("the certificate", &args.certificate);
    outputs.claim("the report (-o)", &args.output)?;
    let bytes = match read_certificate(&args.certificate) {
        Ok(b) => b,
        Err(e) => {
            errln!("tubecert: {e:#}");
            return Ok(Exit::BadInput);
        }
    };
    // Strict JSON (size, depth, duplicate keys), checked without a tree; the
    // report then reads the text itself ([`report`]'s view).
    let cert = match crate::json::check_strict_bytes(&bytes)
        .with_context(|| format!("reading {}", args.certificate.display()))
    {
        Ok(text) => text,
        Err(e) => {
            errln!("tubecert: {e:#}");
            return Ok(Exit::BadInput);
        }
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
            errln!(
                "tubecert report: cannot tell the format from {} ({}): name it .html or .md, or give --format html|md",
                args.output.display(),
                other.map_or("no extension".to_string(), |e| format!("extension .{e}"))
            );
            return Ok(Exit::BadInput);
        }
    };
    let result = match format {
        ReportFormat::Html => report::render_html_checked(cert).map(|html| (html, Vec::new())),
        ReportFormat::Md => {
            let stem = args
                .output
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "report".into());
            let options = report::MarkdownOptions {
                figure_stem: stem,
                html_link: args.html_link.clone(),
            };
            report::render_markdown_checked(cert, &options).map(|r| (r.text, r.figures))
        }
    };
    let (text, figures) = match result {
        Ok(x) => x,
        Err(e) => {
            errln!("tubecert: {}: {e}", args.certificate.display());
            return Ok(Exit::BadInput);
        }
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
        errln!("tubecert: {e:#}");
        return Ok(Exit::BadInput);
    }
    if !args.quiet {
        outln!("wrote {}", written.join(", "));
    }
    Ok(Exit::Ok)
}
