//! The self-contained HTML report: one file, one inline `<style>`, figures inlined (SVG markup
//! or PNG as a base64 `data:` URI), no script and no external resource, so it opens offline.
//! Every piece of text is HTML-escaped; only figure SVG markup is inserted as markup.

use std::fmt::Write as _;

use crate::Figure;

/// A whole report: a title, an optional subtitle line, then blocks in order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Report {
    pub title: String,
    /// One line under the title (e.g. the command and version that produced it).
    pub subtitle: Option<String>,
    pub blocks: Vec<Block>,
}

/// One element of a report.
#[derive(Debug, Clone, PartialEq)]
pub enum Block {
    /// A paragraph of plain text (escaped).
    Paragraph(String),
    /// Preformatted text, e.g. a command line (escaped, monospace).
    Code(String),
    /// A bulleted list of plain-text items.
    List(Vec<String>),
    /// A titled section holding more blocks; sections nest (h2, h3, h4...).
    Section(Section),
    /// A figure with a caption.
    Figure(ReportFigure),
    /// A table.
    Table(Table),
    /// A claim of the paper and whether it held.
    Claim(Claim),
}

/// A titled group of blocks.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Section {
    pub title: String,
    pub blocks: Vec<Block>,
}

/// The image of a report figure.
#[derive(Debug, Clone, PartialEq)]
pub enum FigureImage {
    /// SVG markup (a document starting with `<svg`; an XML prolog is dropped), inlined.
    Svg(String),
    /// PNG bytes, inlined as a base64 `data:` URI.
    Png(Vec<u8>),
}

/// A figure with its caption (and alternative text for the PNG case).
#[derive(Debug, Clone, PartialEq)]
pub struct ReportFigure {
    pub caption: String,
    pub image: FigureImage,
}

/// A table: a header row, body rows and an optional caption. Cells that look like numbers are
/// right-aligned.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Table {
    pub caption: Option<String>,
    pub header: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

/// Whether a claim held.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    Held,
    DidNotHold,
    /// The runs cannot decide it (a part missing, no exact optimum, ...).
    NotTestable,
}

impl Verdict {
    /// The words shown in the report.
    pub fn label(self) -> &'static str {
        match self {
            Verdict::Held => "held",
            Verdict::DidNotHold => "did not hold",
            Verdict::NotTestable => "not testable here",
        }
    }

    fn class(self) -> &'static str {
        match self {
            Verdict::Held => "held",
            Verdict::DidNotHold => "failed",
            Verdict::NotTestable => "mixed",
        }
    }
}

/// A claim under test, the rule that decides it, its verdict and the evidence (computed
/// numbers, in words).
#[derive(Debug, Clone, PartialEq)]
pub struct Claim {
    pub claim: String,
    /// The rule the verdict follows, written before the numbers are known (may be empty).
    pub rule: String,
    pub verdict: Verdict,
    pub evidence: String,
}

impl Report {
    /// An empty report with a title.
    pub fn new(title: impl Into<String>) -> Self {
        Self {
            title: title.into(),
            subtitle: None,
            blocks: Vec::new(),
        }
    }

    /// Appends a block.
    pub fn push(&mut self, block: Block) -> &mut Self {
        self.blocks.push(block);
        self
    }
}

impl Section {
    /// An empty section.
    pub fn new(title: impl Into<String>) -> Self {
        Self {
            title: title.into(),
            blocks: Vec::new(),
        }
    }

    /// Appends a block.
    pub fn push(&mut self, block: Block) -> &mut Self {
        self.blocks.push(block);
        self
    }
}

impl ReportFigure {
    /// A figure shown as its SVG.
    pub fn svg(caption: impl Into<String>, figure: &Figure) -> Self {
        Self {
            caption: caption.into(),
            image: FigureImage::Svg(figure.svg.clone()),
        }
    }

    /// A figure shown as its PNG.
    pub fn png(caption: impl Into<String>, figure: &Figure) -> Self {
        Self {
            caption: caption.into(),
            image: FigureImage::Png(figure.png.clone()),
        }
    }
}

impl Block {
    /// A paragraph.
    pub fn paragraph(text: impl Into<String>) -> Self {
        Block::Paragraph(text.into())
    }

    /// A claim block.
    pub fn claim(claim: impl Into<String>, verdict: Verdict, evidence: impl Into<String>) -> Self {
        Block::Claim(Claim {
            claim: claim.into(),
            rule: String::new(),
            verdict,
            evidence: evidence.into(),
        })
    }
}

/// Escapes text for HTML element content and attribute values.
pub fn escape_html(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// Standard base64 (RFC 4648, with padding).
pub fn base64_encode(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            *chunk.get(1).unwrap_or(&0),
            *chunk.get(2).unwrap_or(&0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        let idx = [(n >> 18) & 63, (n >> 12) & 63, (n >> 6) & 63, n & 63];
        for (k, &i) in idx.iter().enumerate() {
            if k <= chunk.len() {
                out.push(char::from(A[i as usize]));
            } else {
                out.push('=');
            }
        }
    }
    out
}

const STYLE: &str = r#"
:root { --fg: #1d1d1f; --muted: #5f6368; --rule: #d9dce1; --bg: #ffffff; --soft: #f5f6f8; }
* { box-sizing: border-box; }
body { margin: 0; background: var(--bg); color: var(--fg);
  font: 16px/1.55 -apple-system, "Segoe UI", "DejaVu Sans", Helvetica, Arial, sans-serif; }
main { max-width: 1000px; margin: 0 auto; padding: 2rem 1.25rem 4rem; }
h1 { font-size: 1.9rem; margin: 0 0 .3rem; }
.subtitle { color: var(--muted); margin: 0 0 1.5rem; }
h2 { font-size: 1.45rem; margin: 2.4rem 0 .8rem; padding-bottom: .25rem; border-bottom: 1px solid var(--rule); }
h3 { font-size: 1.2rem; margin: 1.8rem 0 .6rem; }
h4, h5, h6 { font-size: 1.05rem; margin: 1.4rem 0 .5rem; }
nav.toc { background: var(--soft); border: 1px solid var(--rule); border-radius: 6px; padding: .6rem 1.2rem; margin: 1rem 0 2rem; }
nav.toc ol { margin: .3rem 0; padding-left: 1.2rem; }
nav.toc a { color: inherit; }
pre { background: var(--soft); border: 1px solid var(--rule); border-radius: 4px; padding: .6rem .8rem; overflow-x: auto; font-size: .9rem; }
figure { margin: 1.5rem 0; text-align: center; }
figure svg, figure img { max-width: 100%; height: auto; border: 1px solid var(--rule); }
figcaption { color: var(--muted); font-size: .92rem; margin-top: .4rem; text-align: left; }
table { border-collapse: collapse; margin: 1.2rem 0; font-size: .93rem; width: auto; max-width: 100%; display: block; overflow-x: auto; }
caption { caption-side: top; text-align: left; color: var(--muted); padding-bottom: .35rem; }
th, td { padding: .32rem .7rem; border-bottom: 1px solid var(--rule); text-align: left; vertical-align: top; }
thead th { border-bottom: 2px solid #9aa0a6; background: var(--soft); }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
tbody tr:nth-child(even) { background: #fafbfc; }
.claim { border: 1px solid var(--rule); border-left: 6px solid #9aa0a6; border-radius: 4px; padding: .7rem 1rem; margin: 1rem 0; }
.claim.held { border-left-color: #1a7f37; }
.claim.failed { border-left-color: #cf222e; }
.claim.mixed { border-left-color: #bf8700; }
.claim .text { font-weight: 600; }
.verdict { display: inline-block; font-size: .8rem; font-weight: 700; text-transform: uppercase; letter-spacing: .04em;
  padding: .05rem .5rem; border-radius: 999px; color: #fff; background: #6e7781; margin-left: .4rem; }
.held .verdict { background: #1a7f37; }
.failed .verdict { background: #cf222e; }
.mixed .verdict { background: #9a6700; }
.claim .evidence { margin: .4rem 0 0; color: #333; }
.bad-figure { color: #cf222e; }
"#;

/// Renders the report as one self-contained HTML document.
pub fn render_html(report: &Report) -> String {
    let mut out = String::with_capacity(64 * 1024);
    let title = escape_html(&report.title);
    let _ = write!(
        out,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>{title}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n<main>\n<h1>{title}</h1>\n"
    );
    if let Some(sub) = &report.subtitle {
        let _ = writeln!(out, "<p class=\"subtitle\">{}</p>", escape_html(sub));
    }
    // Table of contents of the top-level sections.
    let sections: Vec<&Section> = report
        .blocks
        .iter()
        .filter_map(|b| {
            if let Block::Section(s) = b {
                Some(s)
            } else {
                None
            }
        })
        .collect();
    if sections.len() >= 2 {
        out.push_str("<nav class=\"toc\"><strong>Contents</strong>\n<ol>\n");
        for (i, s) in sections.iter().enumerate() {
            let _ = writeln!(
                out,
                "<li><a href=\"#s{}\">{}</a></li>",
                i + 1,
                escape_html(&s.title)
            );
        }
        out.push_str("</ol>\n</nav>\n");
    }
    let mut st = State::default();
    for b in &report.blocks {
        block(&mut out, b, 2, &mut st);
    }
    out.push_str("</main>\n</body>\n</html>\n");
    out
}

#[derive(Default)]
struct State {
    figures: usize,
    tables: usize,
    top_sections: usize,
}

fn block(out: &mut String, b: &Block, depth: usize, st: &mut State) {
    match b {
        Block::Paragraph(t) => {
            let _ = writeln!(out, "<p>{}</p>", escape_html(t));
        }
        Block::Code(t) => {
            let _ = writeln!(out, "<pre><code>{}</code></pre>", escape_html(t));
        }
        Block::List(items) => {
            out.push_str("<ul>\n");
            for i in items {
                let _ = writeln!(out, "<li>{}</li>", escape_html(i));
            }
            out.push_str("</ul>\n");
        }
        Block::Section(s) => {
            let h = depth.min(6);
            let id = if depth == 2 {
                st.top_sections += 1;
                format!(" id=\"s{}\"", st.top_sections)
            } else {
                String::new()
            };
            let _ = writeln!(out, "<section>\n<h{h}{id}>{}</h{h}>", escape_html(&s.title));
            for b in &s.blocks {
                block(out, b, depth + 1, st);
            }
            out.push_str("</section>\n");
        }
        Block::Figure(f) => {
            st.figures += 1;
            let caption = escape_html(&f.caption);
            out.push_str("<figure>\n");
            match &f.image {
                FigureImage::Svg(svg) => match inline_svg(svg) {
                    Some(s) => out.push_str(s),
                    None => out.push_str(
                        "<p class=\"bad-figure\">(figure omitted: not an SVG document)</p>",
                    ),
                },
                FigureImage::Png(png) => {
                    let _ = write!(
                        out,
                        "<img alt=\"{caption}\" src=\"data:image/png;base64,{}\">",
                        base64_encode(png)
                    );
                }
            }
            let _ = writeln!(
                out,
                "\n<figcaption><strong>Figure {}.</strong> {caption}</figcaption>\n</figure>",
                st.figures
            );
        }
        Block::Table(t) => {
            st.tables += 1;
            out.push_str("<table>\n");
            match &t.caption {
                Some(c) => {
                    let _ = writeln!(
                        out,
                        "<caption><strong>Table {}.</strong> {}</caption>",
                        st.tables,
                        escape_html(c)
                    );
                }
                None => {
                    let _ = writeln!(
                        out,
                        "<caption><strong>Table {}.</strong></caption>",
                        st.tables
                    );
                }
            }
            if !t.header.is_empty() {
                out.push_str("<thead><tr>");
                for h in &t.header {
                    let _ = write!(out, "<th scope=\"col\">{}</th>", escape_html(h));
                }
                out.push_str("</tr></thead>\n");
            }
            out.push_str("<tbody>\n");
            for r in &t.rows {
                out.push_str("<tr>");
                for c in r {
                    let class = if looks_numeric(c) {
                        " class=\"num\""
                    } else {
                        ""
                    };
                    let _ = write!(out, "<td{class}>{}</td>", escape_html(c));
                }
                out.push_str("</tr>\n");
            }
            out.push_str("</tbody>\n</table>\n");
        }
        Block::Claim(c) => {
            let _ = writeln!(
                out,
                "<div class=\"claim {}\">\n<div><span class=\"text\">{}</span>\
                 <span class=\"verdict\">{}</span></div>\n{}<p class=\"evidence\">{}</p>\n</div>",
                c.verdict.class(),
                escape_html(&c.claim),
                c.verdict.label(),
                if c.rule.is_empty() {
                    String::new()
                } else {
                    format!(
                        "<p class=\"evidence\"><b>Rule:</b> {}</p>\n",
                        escape_html(&c.rule)
                    )
                },
                escape_html(&c.evidence)
            );
        }
    }
}

/// The `<svg ...>...</svg>` element of an SVG document, or None when it is not one or holds
/// active content.
fn inline_svg(svg: &str) -> Option<&str> {
    let start = svg.find("<svg")?;
    let prolog = &svg[..start];
    if !prolog.trim().is_empty() && !prolog.trim_start().starts_with("<?xml") {
        return None;
    }
    let end = svg.rfind("</svg>")? + "</svg>".len();
    let body = &svg[start..end];
    let lower = body.to_ascii_lowercase();
    if lower.contains("<script")
        || lower.contains("<foreignobject")
        || lower.contains("javascript:")
    {
        return None;
    }
    Some(body)
}

/// A number, optionally signed, with decimals, exponent, a trailing % or a ± part.
fn looks_numeric(s: &str) -> bool {
    let s = s.trim();
    let s = s.strip_suffix('%').unwrap_or(s);
    let mut parts = s.split(['±', ' ']).filter(|p| !p.is_empty()).peekable();
    parts.peek().is_some() && parts.all(|p| p.parse::<f64>().is_ok())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_rfc4648_vectors() {
        let cases = [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ];
        for (i, o) in cases {
            assert_eq!(base64_encode(i.as_bytes()), o, "{i}");
        }
        assert_eq!(base64_encode(&[0xFF, 0xEF, 0xBE]), "/+++");
    }

    #[test]
    fn escaping_covers_markup_characters() {
        assert_eq!(
            escape_html("<a href='x'>&\"</a>"),
            "&lt;a href=&#39;x&#39;&gt;&amp;&quot;&lt;/a&gt;"
        );
    }

    #[test]
    fn numeric_cells_are_recognised() {
        for s in ["1", "-2.5", "1e-3", "12.5%", "0.81 ± 0.02", " 3 "] {
            assert!(looks_numeric(s), "{s}");
        }
        for s in ["", "MDP", "5 x 5", "n/a", "±"] {
            assert!(!looks_numeric(s), "{s}");
        }
    }

    #[test]
    fn svg_with_script_is_not_inlined() {
        assert_eq!(inline_svg("<svg><script>x</script></svg>"), None);
        assert_eq!(inline_svg("hello <svg></svg>"), None);
        assert_eq!(
            inline_svg("<?xml version=\"1.0\"?>\n<svg a=\"1\"></svg>\n"),
            Some("<svg a=\"1\"></svg>")
        );
    }
}
