//! Writing an imported plan as a stream ([`write_json`]): no JSON tree,
//! one segment a line, for plans of 10⁶ segments (fleet logs). Producer
//! code: it lives here, not in the trusted `plan` module, which only reads.

use serde::Serialize;

use crate::plan::{Plan, PLAN_FORMAT};
use crate::tube::{Segment, Tube};

/// Writes `plan` streamed from its tubes (no JSON tree: a plan of 10⁶
/// segments costs its own memory only), the members in the order of
/// [`Plan::to_json_string`], indented down to the segments and each segment
/// on one line (less than half the indented size: 10⁶ 2-D linear segments
/// are 232 MB instead of 535 MB); returns the bytes written. It reads back
/// as the same plan (`tubecert-plan/v1`).
pub fn write_json(plan: &Plan, out: impl std::io::Write) -> std::io::Result<u64> {
    use serde::ser::SerializeSeq;
    // The members in the order the tree writes them (sorted keys).
    #[derive(Serialize)]
    struct View<'a> {
        format: &'a str,
        horizon: f64,
        #[serde(skip_serializing_if = "Option::is_none")]
        negotiation: Option<serde_json::Value>,
        scenario: &'a str,
        #[serde(skip_serializing_if = "Option::is_none")]
        scenario_sha256: Option<&'a str>,
        tubes: Tubes<'a>,
    }
    struct Tubes<'a>(&'a [Tube]);
    impl Serialize for Tubes<'_> {
        fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
            #[derive(Serialize)]
            struct TubeView<'a> {
                agent: &'a str,
                segments: Segments<'a>,
            }
            let mut seq = s.serialize_seq(Some(self.0.len()))?;
            for t in self.0 {
                seq.serialize_element(&TubeView {
                    agent: t.agent(),
                    segments: Segments(t.segments()),
                })?;
            }
            seq.end()
        }
    }
    struct Segments<'a>(&'a [Segment]);
    impl Serialize for Segments<'_> {
        fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
            #[derive(Serialize)]
            struct SegmentView<'a> {
                lower: &'a [Vec<f64>],
                t0: f64,
                t1: f64,
                upper: &'a [Vec<f64>],
            }
            let mut seq = s.serialize_seq(Some(self.0.len()))?;
            for g in self.0 {
                seq.serialize_element(&SegmentView {
                    lower: g.lower_all(),
                    t0: g.t0(),
                    t1: g.t1(),
                    upper: g.upper_all(),
                })?;
            }
            seq.end()
        }
    }
    let view = View {
        format: PLAN_FORMAT,
        horizon: plan.horizon,
        negotiation: plan.negotiation.as_ref().map(|n| {
            serde_json::to_value(n).expect("a negotiation log is finite (plan invariant)")
        }),
        scenario: &plan.scenario,
        scenario_sha256: plan.scenario_sha256.as_deref(),
        tubes: Tubes(&plan.tubes),
    };
    let mut counted = Counted {
        inner: out,
        bytes: 0,
    };
    let mut ser = serde_json::Serializer::with_formatter(&mut counted, SegmentLines::default());
    view.serialize(&mut ser).map_err(std::io::Error::other)?;
    std::io::Write::write_all(&mut counted, b"\n")?;
    std::io::Write::flush(&mut counted)?;
    Ok(counted.bytes)
}

/// JSON indented by two spaces down to [`SegmentLines::INDENTED`] levels
/// (the plan, its tubes, a tube, its segments), compact below: one segment
/// a line.
#[derive(Default)]
struct SegmentLines {
    /// Containers open.
    depth: usize,
    /// Whether the innermost container has a value yet.
    has_value: bool,
}

impl SegmentLines {
    const INDENTED: usize = 4;

    fn newline<W: ?Sized + std::io::Write>(&self, w: &mut W, depth: usize) -> std::io::Result<()> {
        w.write_all(b"\n")?;
        for _ in 0..depth {
            w.write_all(b"  ")?;
        }
        Ok(())
    }

    fn begin<W: ?Sized + std::io::Write>(&mut self, w: &mut W, open: &[u8]) -> std::io::Result<()> {
        self.depth += 1;
        self.has_value = false;
        w.write_all(open)
    }

    fn end<W: ?Sized + std::io::Write>(&mut self, w: &mut W, close: &[u8]) -> std::io::Result<()> {
        let indented = self.depth <= Self::INDENTED;
        self.depth -= 1;
        if indented && self.has_value {
            self.newline(w, self.depth)?;
        }
        w.write_all(close)
    }

    fn item<W: ?Sized + std::io::Write>(&mut self, w: &mut W, first: bool) -> std::io::Result<()> {
        if !first {
            w.write_all(b",")?;
        }
        if self.depth <= Self::INDENTED {
            self.newline(w, self.depth)?;
        }
        Ok(())
    }
}

impl serde_json::ser::Formatter for SegmentLines {
    fn begin_array<W: ?Sized + std::io::Write>(&mut self, w: &mut W) -> std::io::Result<()> {
        self.begin(w, b"[")
    }
    fn end_array<W: ?Sized + std::io::Write>(&mut self, w: &mut W) -> std::io::Result<()> {
        self.end(w, b"]")
    }
    fn begin_array_value<W: ?Sized + std::io::Write>(
        &mut self,
        w: &mut W,
        first: bool,
    ) -> std::io::Result<()> {
        self.item(w, first)
    }
    fn end_array_value<W: ?Sized + std::io::Write>(&mut self, _: &mut W) -> std::io::Result<()> {
        self.has_value = true;
        Ok(())
    }
    fn begin_object<W: ?Sized + std::io::Write>(&mut self, w: &mut W) -> std::io::Result<()> {
        self.begin(w, b"{")
    }
    fn end_object<W: ?Sized + std::io::Write>(&mut self, w: &mut W) -> std::io::Result<()> {
        self.end(w, b"}")
    }
    fn begin_object_key<W: ?Sized + std::io::Write>(
        &mut self,
        w: &mut W,
        first: bool,
    ) -> std::io::Result<()> {
        self.item(w, first)
    }
    fn begin_object_value<W: ?Sized + std::io::Write>(&mut self, w: &mut W) -> std::io::Result<()> {
        w.write_all(if self.depth <= Self::INDENTED {
            b": "
        } else {
            b":"
        })
    }
    fn end_object_value<W: ?Sized + std::io::Write>(&mut self, _: &mut W) -> std::io::Result<()> {
        self.has_value = true;
        Ok(())
    }
}

/// A writer that counts the bytes through it.
struct Counted<W> {
    inner: W,
    bytes: u64,
}

impl<W: std::io::Write> std::io::Write for Counted<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.inner.write(buf)?;
        self.bytes += n as u64;
        Ok(n)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}
