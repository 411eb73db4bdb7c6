// Renders a tubecert Markdown summary with a GFM renderer (markdown-it:
// CommonMark, GFM tables and autolinks) and checks that it works where it is
// read (a pull-request comment, $GITHUB_STEP_SUMMARY), where a relative
// address is broken:
//   - the verification banner is the first heading and says STANDING;
//   - the content is in tables (at least one table is rendered);
//   - every image is an absolute http(s) address under BASE whose file was
//     written to DIR (the files to publish there), and is an SVG;
//   - every link is an absolute http(s) address (or, given HTML, an anchor
//     of that HTML report that exists).
//
//   node md-check.mjs --expect STANDING SUMMARY.md [--base BASE DIR] [--html URL REPORT.html]
//
// Exits 1 on a broken image or link, 2 on usage errors.
import MarkdownIt from "markdown-it";
import fs from "node:fs";
import path from "node:path";

const args = process.argv.slice(2);
if (args.length < 3 || args[0] !== "--expect") {
  console.error("usage: node md-check.mjs --expect STANDING SUMMARY.md [--base BASE DIR] [--html URL REPORT.html]");
  process.exit(2);
}
const expected = args[1];
const file = args[2];
let base = null, dir = null, htmlUrl = null, htmlFile = null;
for (let i = 3; i < args.length; i++) {
  if (args[i] === "--base") { base = args[++i]; dir = args[++i]; }
  else if (args[i] === "--html") { htmlUrl = args[++i]; htmlFile = args[++i]; }
  else { console.error(`md-check: unknown argument ${args[i]}`); process.exit(2); }
}
const md = new MarkdownIt({ html: false, linkify: true });
const text = fs.readFileSync(file, "utf8");
const tokens = md.parse(text, {});
const failures = [];
const images = [], links = [];
const walk = (ts) => {
  for (const t of ts) {
    if (t.type === "image") images.push(t.attrGet("src"));
    if (t.type === "link_open") links.push(t.attrGet("href"));
    if (t.children) walk(t.children);
  }
};
walk(tokens);
const rendered = md.render(text);
const absolute = (u) => /^https?:\/\/[^\s/]+/i.test(u || "");

const firstHeading = tokens.findIndex((t) => t.type === "heading_open");
const heading = firstHeading >= 0 ? tokens[firstHeading + 1].content : "";
const want = expected === "not-verified" ? "NOT VERIFIED" : "VERIFIED: " + expected.replace("-", " ").toUpperCase();
if (!heading.includes(want)) failures.push(`the first heading does not say ${want}: ${heading}`);
if (!rendered.includes("<table>")) failures.push("no table rendered");
if (rendered.includes("<img") !== images.length > 0) failures.push("image count mismatch");
for (const src of images) {
  if (!absolute(src)) { failures.push(`image with a relative address: ${src}`); continue; }
  if (!base || !src.startsWith(base)) { failures.push(`image outside the base address: ${src}`); continue; }
  const f = path.join(dir, decodeURIComponent(src.slice(base.length)));
  if (!fs.existsSync(f)) failures.push(`image ${src}: its file ${f} was not written`);
  else if (!fs.readFileSync(f, "utf8").startsWith("<svg")) failures.push(`image ${src}: ${f} is not an SVG`);
}
let ids = null;
if (htmlFile) ids = new Set([...fs.readFileSync(htmlFile, "utf8").matchAll(/ id="([^"]+)"/g)].map((m) => m[1]));
for (const href of links) {
  if (!absolute(href)) { failures.push(`link with a relative address: ${href}`); continue; }
  if (htmlUrl && href.startsWith(htmlUrl + "#") && ids && !ids.has(href.slice(htmlUrl.length + 1))) {
    failures.push(`link to a missing anchor of the HTML report: ${href}`);
  }
}
for (const f of failures) console.error(`md-check: FAIL ${file}: ${f}`);
if (!failures.length) {
  console.log(`md-check: ${file}: rendered by markdown-it, ${images.length} images and ${links.length} links, none broken; banner ${want}`);
}
process.exit(failures.length ? 1 : 0);
