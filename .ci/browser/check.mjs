// Opens a tubecert auditor report in headless Chromium (Debian's
// /usr/bin/chromium, driven by playwright-core) and checks what a reader
// sees:
//   - the page loads without a console message or a failed request (the
//     report has no scripts and no external assets);
//   - exactly one verification banner, whose data-standing is the expected
//     one (certified, refuted, falsified, inconclusive, conditions-fail,
//     not-verified) and whose heading says it;
//   - no two text elements overlap (bounding boxes, inside each figure and
//     across the page's text blocks);
//   - nothing in a figure lies outside the figure (no clipped tick or start
//     and target labels), and nothing is wider than the page;
// and saves a screenshot of the top of the page.
//
//   node check.mjs --expect STANDING REPORT.html SHOT.png [HEIGHT]
//
// Prints one line per check and exits 1 on any failure (listing the first
// offending elements), 2 on usage errors.
import { chromium } from "playwright-core";
import path from "node:path";

const args = process.argv.slice(2);
if (args.length < 4 || args[0] !== "--expect") {
  console.error("usage: node check.mjs --expect STANDING REPORT.html SHOT.png [HEIGHT]");
  process.exit(2);
}
const [, expected, report, shot, heightArg] = args;
const height = Number(heightArg || 2400);
const executablePath = process.env.CHROMIUM || "/usr/bin/chromium";

const browser = await chromium.launch({
  executablePath,
  args: ["--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage"],
});
const failures = [];
const fail = (what, details) => failures.push({ what, details });
try {
  const page = await browser.newPage({ viewport: { width: 1280, height: 900 } });
  const messages = [];
  page.on("console", (m) => messages.push(`${m.type()}: ${m.text()}`));
  page.on("pageerror", (e) => messages.push(`page error: ${e.message}`));
  page.on("requestfailed", (r) => messages.push(`request failed: ${r.url()}`));
  const started = Date.now();
  await page.goto("file://" + path.resolve(report), { waitUntil: "load", timeout: 60000 });
  const loaded = Date.now() - started;
  if (messages.length) fail("console messages or failed requests", messages.slice(0, 10));

  const result = await page.evaluate(() => {
    const visible = (r) => r.w > 0.5 && r.h > 0.5;
    const rect = (e) => {
      const r = e.getBoundingClientRect();
      return { x0: r.left + scrollX, y0: r.top + scrollY, x1: r.right + scrollX, y1: r.bottom + scrollY, w: r.width, h: r.height };
    };
    const name = (e) => {
      const t = (e.textContent || "").trim().replace(/\s+/g, " ");
      return `<${e.tagName.toLowerCase()}> "${t.slice(0, 60)}"`;
    };
    // Pairs of boxes that overlap by more than `tol` px in both directions
    // (sort and sweep on x).
    const overlaps = (items, tol) => {
      const out = [];
      items.sort((a, b) => a.r.x0 - b.r.x0);
      for (let i = 0; i < items.length && out.length < 20; i++) {
        const a = items[i];
        for (let j = i + 1; j < items.length; j++) {
          const b = items[j];
          if (b.r.x0 >= a.r.x1 - tol) break;
          const dx = Math.min(a.r.x1, b.r.x1) - Math.max(a.r.x0, b.r.x0);
          const dy = Math.min(a.r.y1, b.r.y1) - Math.max(a.r.y0, b.r.y0);
          if (dx > tol && dy > tol && !a.e.contains(b.e) && !b.e.contains(a.e)) {
            out.push(`${name(a.e)} overlaps ${name(b.e)}`);
          }
        }
      }
      return out;
    };
    const banners = [...document.querySelectorAll("[data-standing]")].map((e) => ({
      standing: e.getAttribute("data-standing"),
      heading: (e.querySelector("h2")?.textContent || "").trim(),
    }));
    // Text inside figures.
    const svgOverlaps = [];
    const outside = [];
    let svgTexts = 0;
    for (const svg of document.querySelectorAll("figure svg")) {
      const box = rect(svg);
      const texts = [...svg.querySelectorAll("text")]
        .filter((e) => (e.textContent || "").trim() !== "")
        .filter((e) => !e.closest("details:not([open])"))
        .map((e) => ({ e, r: rect(e) }))
        .filter((t) => visible(t.r));
      svgTexts += texts.length;
      svgOverlaps.push(...overlaps(texts, 0.5));
      for (const e of svg.querySelectorAll("text, rect, line, circle, polyline, polygon, path")) {
        const r = rect(e);
        if (!visible(r) && e.tagName !== "line") continue;
        if (r.x0 < box.x0 - 1 || r.y0 < box.y0 - 1 || r.x1 > box.x1 + 1 || r.y1 > box.y1 + 1) {
          const fig = svg.closest("figure")?.id || "?";
          if (outside.length < 20) outside.push(`${fig}: ${name(e)} at [${r.x0.toFixed(0)},${r.y0.toFixed(0)}]-[${r.x1.toFixed(0)},${r.y1.toFixed(0)}] outside [${box.x0.toFixed(0)},${box.y0.toFixed(0)}]-[${box.x1.toFixed(0)},${box.y1.toFixed(0)}]`);
        }
      }
      const fig = svg.closest("figure");
      if (fig && box.x1 > rect(fig).x1 + 1 && outside.length < 20) outside.push(`${fig.id}: the figure is wider than its box`);
    }
    // Page text outside figures: the leaves of the text flow.
    const blocks = [...document.querySelectorAll("h1, h2, h3, h4, p, li, th, td, figcaption, summary, pre, span.verdict")]
      .filter((e) => !e.closest("svg"))
      // Not laid out: the body of a closed <details>.
      .filter((e) => e.tagName === "SUMMARY" || !e.closest("details:not([open])"))
      .map((e) => ({ e, r: rect(e) }))
      .filter((t) => visible(t.r));
    const pageOverlaps = overlaps(blocks, 1.0);
    const wide = document.documentElement.scrollWidth > window.innerWidth + 1;
    const ids = ["summary", "proves", "tested", "arena", "closest", "arrival", "tubes", "negotiation",
                 "obligations", "side-conditions", "falsification", "checker", "signature"];
    const missing = ids.filter((id) => !document.querySelector(`section#${id} > h2`));
    return { missing, banners, svgOverlaps, outside, pageOverlaps, svgTexts, blocks: blocks.length, wide,
             sections: document.querySelectorAll("section").length, figures: document.querySelectorAll("figure svg").length };
  });

  if (result.banners.length !== 1) fail(`expected one verification banner, found ${result.banners.length}`, result.banners);
  else if (result.banners[0].standing !== expected) fail(`banner standing ${result.banners[0].standing}, expected ${expected}`, result.banners);
  else {
    const want = expected === "not-verified" ? "NOT VERIFIED" : "VERIFIED: " + expected.replace("-", " ").toUpperCase();
    if (!result.banners[0].heading.startsWith(want)) fail(`banner heading does not say ${want}`, result.banners);
  }
  if (result.figures === 0) fail("no figure rendered", []);
  if (result.missing.length) fail("sections missing", result.missing);
  if (result.svgOverlaps.length) fail("overlapping text in figures", result.svgOverlaps);
  if (result.outside.length) fail("figure elements outside their figure", result.outside);
  if (result.pageOverlaps.length) fail("overlapping text blocks", result.pageOverlaps);
  if (result.wide) fail("the page is wider than the window (horizontal scrolling)", []);

  await page.setViewportSize({ width: 1280, height });
  await page.screenshot({ path: shot, clip: { x: 0, y: 0, width: 1280, height } });
  console.log(`browser-check: ${report}: loaded in ${loaded} ms; ${result.sections} sections, ${result.figures} figures, ${result.svgTexts} figure texts and ${result.blocks} text blocks checked; banner ${result.banners.map((b) => b.standing).join(",")}; screenshot ${shot}`);
} finally {
  await browser.close();
}
for (const f of failures) {
  console.error(`browser-check: FAIL ${report}: ${f.what}`);
  for (const d of f.details.slice(0, 12)) console.error(`  ${typeof d === "string" ? d : JSON.stringify(d)}`);
}
process.exit(failures.length ? 1 : 0);
