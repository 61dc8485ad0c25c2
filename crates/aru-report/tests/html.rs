//! The HTML report: escaping, self-containment, every figure and table present.

use aru_report::{
    Block, FigureImage, LineChart, Report, ReportFigure, Section, Series, Table, Verdict,
    line_chart, render_html,
};

const SVG_NS: &str = "http://www.w3.org/2000/svg";

fn small_figure(title: &'static str) -> aru_report::Figure {
    let c = LineChart {
        title,
        x_label: "episode",
        y_label: "reward",
        series: vec![Series {
            name: "MDP".into(),
            xs: vec![0.0, 1.0, 2.0],
            ys: vec![0.0, 1.0, 0.5],
            band: None,
            dashed: false,
        }],
        hlines: vec![],
        log_y: false,
    };
    line_chart(&c, 400, 300).expect("draws")
}

fn sample_report() -> Report {
    let evil = "<script>alert('x')</script> & \"quotes\"";
    let mut r = Report::new(format!("Report {evil}"));
    r.subtitle = Some(evil.into());
    let mut s = Section::new(format!("Section {evil}"));
    s.push(Block::paragraph(evil));
    s.push(Block::Code(evil.into()));
    s.push(Block::List(vec![evil.into(), "plain".into()]));
    s.push(Block::Figure(ReportFigure::svg(
        format!("SVG figure {evil}"),
        &small_figure("First figure"),
    )));
    s.push(Block::Figure(ReportFigure::png(
        format!("PNG figure {evil}"),
        &small_figure("Second figure"),
    )));
    s.push(Block::Table(Table {
        caption: Some(format!("Gamma selection {evil}")),
        header: vec!["gamma".into(), evil.into()],
        rows: vec![
            vec!["0.9".into(), evil.into()],
            vec!["0.99".into(), "1.5 ± 0.1".into()],
        ],
    }));
    let mut inner = Section::new("Inner");
    inner.push(Block::Table(Table {
        caption: None,
        header: vec!["a".into()],
        rows: vec![vec!["1".into()]],
    }));
    inner.push(Block::claim(evil, Verdict::Held, evil));
    inner.push(Block::claim(
        "SARSA wins on large grids",
        Verdict::DidNotHold,
        "40 x 40: 3.1 vs 3.4",
    ));
    inner.push(Block::claim(
        "Shortest path",
        Verdict::NotTestable,
        "2 of 3 seeds",
    ));
    s.push(Block::Section(inner));
    r.push(Block::Section(s));
    r.push(Block::Section(Section::new("Second section")));
    r
}

#[test]
fn text_is_escaped_everywhere() {
    let html = render_html(&sample_report());
    assert!(
        !html.to_ascii_lowercase().contains("<script"),
        "an unescaped script tag"
    );
    assert!(
        html.contains("&lt;script&gt;alert(&#39;x&#39;)&lt;/script&gt; &amp; &quot;quotes&quot;")
    );
    // Title, subtitle, section, paragraph, code, list, 2 captions, table caption, header, cell,
    // claim text and evidence: every one escaped.
    assert!(
        html.matches("&lt;script&gt;").count() >= 13,
        "{}",
        html.matches("&lt;script&gt;").count()
    );
}

#[test]
fn the_report_is_self_contained() {
    let html = render_html(&sample_report());
    let without_ns = html.replace(SVG_NS, "");
    assert!(!without_ns.contains("http://") && !without_ns.contains("https://"));
    assert!(!html.contains("<link") && !html.contains("@import") && !html.contains("url("));
    assert_eq!(html.matches("<style>").count(), 1);
    // Every src is inline data.
    for (i, _) in html.match_indices("src=\"") {
        assert!(html[i..].starts_with("src=\"data:image/png;base64,"));
    }
    assert!(html.starts_with("<!DOCTYPE html>") && html.trim_end().ends_with("</html>"));
}

#[test]
fn every_figure_table_and_claim_is_included() {
    let report = sample_report();
    let html = render_html(&report);
    assert_eq!(html.matches("<figure>").count(), 2);
    assert_eq!(
        html.matches("<svg").count(),
        1,
        "the SVG figure is inlined once"
    );
    assert!(
        html.contains(">\nFirst figure\n<"),
        "the SVG's own title is in the page"
    );
    assert_eq!(html.matches("src=\"data:image/png;base64,").count(), 1);
    assert!(html.contains("Figure 1.") && html.contains("Figure 2."));
    assert_eq!(html.matches("<table>").count(), 2);
    assert!(html.contains("Table 1.") && html.contains("Table 2."));
    assert!(html.contains("<td class=\"num\">1.5 ± 0.1</td>"));
    assert!(
        html.contains("claim held")
            && html.contains("claim failed")
            && html.contains("claim mixed")
    );
    for v in ["held", "did not hold", "not testable here"] {
        assert!(
            html.contains(&format!("<span class=\"verdict\">{v}</span>")),
            "{v}"
        );
    }
    // The table of contents links both top-level sections, and nested sections get h3.
    assert!(html.contains("href=\"#s1\"") && html.contains("href=\"#s2\""));
    assert!(html.contains("<h3>Inner</h3>"));
}

#[test]
fn the_png_data_uri_decodes_to_the_figure() {
    let fig = small_figure("Second figure");
    let mut r = Report::new("t");
    r.push(Block::Figure(ReportFigure {
        caption: "c".into(),
        image: FigureImage::Png(fig.png.clone()),
    }));
    let html = render_html(&r);
    let start = html.find("base64,").expect("data URI") + "base64,".len();
    let end = start + html[start..].find('"').expect("closing quote");
    assert_eq!(decode_base64(&html[start..end]), fig.png);
}

/// An independent base64 decoder (standard alphabet, padding).
fn decode_base64(s: &str) -> Vec<u8> {
    let val = |c: u8| -> u32 {
        match c {
            b'A'..=b'Z' => u32::from(c - b'A'),
            b'a'..=b'z' => u32::from(c - b'a') + 26,
            b'0'..=b'9' => u32::from(c - b'0') + 52,
            b'+' => 62,
            b'/' => 63,
            _ => panic!("bad base64 char {c}"),
        }
    };
    let mut out = Vec::new();
    for q in s.as_bytes().chunks(4) {
        let pad = q.iter().filter(|&&c| c == b'=').count();
        let n = q
            .iter()
            .filter(|&&c| c != b'=')
            .fold(0u32, |acc, &c| (acc << 6) | val(c))
            << (6 * pad);
        let bytes = [(n >> 16) as u8, (n >> 8) as u8, n as u8];
        out.extend_from_slice(&bytes[..3 - pad]);
    }
    out
}

#[test]
fn svg_with_active_content_is_refused() {
    let mut r = Report::new("t");
    r.push(Block::Figure(ReportFigure {
        caption: "bad".into(),
        image: FigureImage::Svg("<svg><script>alert(1)</script></svg>".into()),
    }));
    let html = render_html(&r);
    assert!(!html.contains("<script"));
    assert!(html.contains("figure omitted"));
}
