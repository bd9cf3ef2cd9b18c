//! The self-contained HTML report: one page, inline CSS, inline SVG plots, no JavaScript and no
//! external resources (no fonts, stylesheets or images from URLs), so it can be opened offline,
//! mailed or archived as a single file.
//!
//! A report is a title and a list of [`Block`]s rendered in order by [`render_html`]. All text
//! is HTML-escaped (`&`, `<`, `>`, `"`, `'`); only [`Block::Svg`] content is inserted as markup.
//! The output is deterministic: no timestamps or generated ids.

use std::fmt::Write as _;

/// One piece of report content.
#[derive(Debug, Clone, PartialEq)]
pub enum Block {
    /// A section heading (`<h2>`; the page title is the only `<h1>`).
    Heading(String),
    /// A paragraph of plain text.
    Paragraph(String),
    /// A table. Cells that parse as a number are right-aligned. Rows shorter than `headers`
    /// are padded with empty cells.
    Table {
        headers: Vec<String>,
        rows: Vec<Vec<String>>,
    },
    /// An SVG document (e.g. from [`super::plot::svg_string`]), inserted as markup, *not*
    /// escaped. A leading XML declaration or doctype is removed, so the content of a standalone
    /// `.svg` file works too. Pass only SVG produced by this crate.
    Svg(String),
    /// Preformatted monospace text, e.g. the scenario file.
    Pre(String),
    /// A two-column key/value list (keys as row headers), e.g. run metadata or summary
    /// metrics.
    KeyValues(Vec<(String, String)>),
}

/// Escape text for HTML element content and attribute values.
pub fn escape_html(text: &str) -> String {
    let mut out = String::with_capacity(text.len() + text.len() / 8);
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

/// Remove a leading XML declaration (`<?xml …?>`) and/or `<!DOCTYPE …>` from an SVG document so
/// it can be placed inline in HTML. Anything else is returned unchanged.
pub fn strip_xml_prolog(svg: &str) -> &str {
    let mut s = svg.trim_start();
    loop {
        let end = if s.starts_with("<?xml") {
            s.find("?>").map(|i| i + 2)
        } else if s.len() >= 9 && s[..9].eq_ignore_ascii_case("<!doctype") {
            s.find('>').map(|i| i + 1)
        } else {
            None
        };
        match end {
            Some(i) => s = s[i..].trim_start(),
            None => return s,
        }
    }
}

const STYLE: &str = r#"
:root { color-scheme: light; }
* { box-sizing: border-box; }
body {
  margin: 0; background: #f4f5f7; color: #212529;
  font-family: system-ui, -apple-system, "Segoe UI", Roboto, "Helvetica Neue", "DejaVu Sans", Arial, sans-serif;
  font-size: 16px; line-height: 1.5;
}
main {
  max-width: 1080px; margin: 0 auto; padding: 2rem 2.5rem 3rem;
  background: #fff; min-height: 100vh; box-shadow: 0 0 12px rgba(0, 0, 0, 0.06);
}
h1 { font-size: 1.9rem; margin: 0 0 1.2rem; padding-bottom: 0.4rem; border-bottom: 3px solid #1f77b4; }
h2 { font-size: 1.35rem; margin: 2.2rem 0 0.8rem; padding-bottom: 0.2rem; border-bottom: 1px solid #dee2e6; }
p { margin: 0.6rem 0; }
.table-wrap { max-width: 100%; overflow-x: auto; margin: 0.8rem 0 1.2rem; }
table { border-collapse: collapse; margin: 0; font-size: 0.92rem; }
th, td { padding: 0.35rem 0.8rem; border-bottom: 1px solid #dee2e6; text-align: left; vertical-align: top; }
thead th { background: #f1f3f5; border-bottom: 2px solid #adb5bd; font-weight: 600; }
tbody tr:nth-child(even) { background: #fafbfc; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
table.kv th { background: transparent; font-weight: 600; white-space: nowrap; color: #495057; }
table.kv td { font-variant-numeric: tabular-nums; }
pre {
  font-family: ui-monospace, "SFMono-Regular", Menlo, Consolas, "DejaVu Sans Mono", "Liberation Mono", monospace;
  font-size: 0.85rem; line-height: 1.45; background: #f8f9fa; border: 1px solid #dee2e6;
  border-radius: 4px; padding: 0.8rem 1rem; overflow-x: auto; white-space: pre;
}
figure.plot { margin: 1rem 0 1.6rem; }
figure.plot svg { display: block; max-width: 100%; height: auto; }
footer { margin-top: 3rem; font-size: 0.8rem; color: #868e96; }
@media print {
  body { background: #fff; }
  main { box-shadow: none; max-width: none; padding: 0; }
  figure.plot, table, pre { break-inside: avoid; }
  .table-wrap { overflow-x: visible; }
}
"#;

/// True for cells that read as a plain number (for right alignment): `-1.5`, `2e-3` and `12`
/// are numeric; `12 %`, `NaN` and `inf` are not.
fn is_numeric(cell: &str) -> bool {
    let t = cell.trim();
    !t.is_empty() && t.parse::<f64>().is_ok() && t.chars().any(|c| c.is_ascii_digit())
}

/// Render a complete HTML document.
///
/// `title` becomes the `<title>` and the page's `<h1>`. Blocks are rendered in order. The page
/// has no scripts and references no external resource; the only URL-like string it can contain
/// is the SVG namespace (`xmlns="http://www.w3.org/2000/svg"`) inside inline plots, which
/// browsers never fetch.
pub fn render_html(title: &str, blocks: &[Block]) -> String {
    let title = escape_html(title);
    let mut out = String::with_capacity(16 * 1024);
    out.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    out.push_str("<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n");
    out.push_str("<meta name=\"generator\" content=\"ridelab\">\n");
    let _ = writeln!(out, "<title>{title}</title>");
    let _ = writeln!(out, "<style>{STYLE}</style>");
    out.push_str("</head>\n<body>\n<main>\n");
    let _ = writeln!(out, "<h1>{title}</h1>");
    for block in blocks {
        render_block(&mut out, block);
    }
    let _ = writeln!(
        out,
        "<footer>Generated by ridelab {}.</footer>",
        escape_html(env!("CARGO_PKG_VERSION"))
    );
    out.push_str("</main>\n</body>\n</html>\n");
    out
}

fn render_block(out: &mut String, block: &Block) {
    match block {
        Block::Heading(text) => {
            let _ = writeln!(out, "<h2>{}</h2>", escape_html(text));
        }
        Block::Paragraph(text) => {
            let _ = writeln!(out, "<p>{}</p>", escape_html(text));
        }
        Block::Table { headers, rows } => {
            // Wide tables (a comparison's metrics) scroll inside their wrapper instead of
            // running off the page.
            out.push_str("<div class=\"table-wrap\">\n<table>\n");
            if !headers.is_empty() {
                out.push_str("<thead><tr>");
                for h in headers {
                    let _ = write!(out, "<th>{}</th>", escape_html(h));
                }
                out.push_str("</tr></thead>\n");
            }
            out.push_str("<tbody>\n");
            for row in rows {
                out.push_str("<tr>");
                let n = row.len().max(headers.len());
                for i in 0..n {
                    let cell = row.get(i).map(String::as_str).unwrap_or("");
                    if is_numeric(cell) {
                        let _ = write!(out, "<td class=\"num\">{}</td>", escape_html(cell));
                    } else {
                        let _ = write!(out, "<td>{}</td>", escape_html(cell));
                    }
                }
                out.push_str("</tr>\n");
            }
            out.push_str("</tbody>\n</table>\n</div>\n");
        }
        Block::Svg(svg) => {
            out.push_str("<figure class=\"plot\">\n");
            out.push_str(strip_xml_prolog(svg).trim_end());
            out.push_str("\n</figure>\n");
        }
        Block::Pre(text) => {
            let _ = writeln!(out, "<pre>{}</pre>", escape_html(text));
        }
        Block::KeyValues(pairs) => {
            out.push_str("<div class=\"table-wrap\">\n<table class=\"kv\">\n<tbody>\n");
            for (k, v) in pairs {
                let _ = writeln!(
                    out,
                    "<tr><th scope=\"row\">{}</th><td>{}</td></tr>",
                    escape_html(k),
                    escape_html(v)
                );
            }
            out.push_str("</tbody>\n</table>\n</div>\n");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every `http://` or `https://` in `html`, except the exact SVG namespace attribute.
    fn foreign_urls(html: &str) -> Vec<String> {
        const NS: &str = "xmlns=\"http://www.w3.org/2000/svg\"";
        let mut found = Vec::new();
        for scheme in ["http://", "https://"] {
            for (i, _) in html.match_indices(scheme) {
                let is_ns = i >= 7 && html.get(i - 7..).is_some_and(|s| s.starts_with(NS));
                if !is_ns {
                    let url: String = html[i..]
                        .chars()
                        .take_while(|c| !c.is_whitespace() && *c != '<')
                        .collect();
                    found.push(url);
                }
            }
        }
        found
    }

    fn sample_svg() -> String {
        "<?xml version=\"1.0\"?>\n<svg width=\"10\" height=\"10\" viewBox=\"0 0 10 10\" \
         xmlns=\"http://www.w3.org/2000/svg\">\n<rect x=\"0\" y=\"0\" width=\"10\" height=\"10\"/>\n</svg>\n"
            .to_string()
    }

    #[test]
    fn escapes_all_text() {
        let nasty = r#"<script>alert("x")</script> & 'q'"#;
        let html = render_html(
            nasty,
            &[
                Block::Heading(nasty.into()),
                Block::Paragraph(nasty.into()),
                Block::Pre(nasty.into()),
                Block::Table {
                    headers: vec![nasty.into()],
                    rows: vec![vec![nasty.into(), "1.5".into()]],
                },
                Block::KeyValues(vec![(nasty.into(), nasty.into())]),
            ],
        );
        assert!(!html.contains("<script"), "{html}");
        assert!(!html.contains("alert(\"x\")"));
        assert!(!html.contains("'q'"));
        assert!(
            html.contains("&lt;script&gt;alert(&quot;x&quot;)&lt;/script&gt; &amp; &#39;q&#39;")
        );
        assert_eq!(
            escape_html("a&b<c>d\"e'f"),
            "a&amp;b&lt;c&gt;d&quot;e&#39;f"
        );
        // The short row was padded, the numeric cell right-aligned.
        assert!(html.contains("<td class=\"num\">1.5</td>"));
    }

    #[test]
    fn page_is_self_contained() {
        let html = render_html(
            "Report",
            &[
                Block::Heading("Plots".into()),
                Block::Svg(sample_svg()),
                Block::Paragraph("see https://example.com".into()),
            ],
        );
        // The only URL allowed is the SVG namespace; the paragraph one is reported.
        assert_eq!(foreign_urls(&html), vec!["https://example.com"]);
        let clean = render_html("Report", &[Block::Svg(sample_svg())]);
        assert!(
            foreign_urls(&clean).is_empty(),
            "{:?}",
            foreign_urls(&clean)
        );
        assert!(clean.contains("xmlns=\"http://www.w3.org/2000/svg\""));
        for needle in ["<script", "<link", "@import", "url(", "src="] {
            assert!(!clean.contains(needle), "found {needle}");
        }
        // The XML declaration of the SVG is not inlined.
        assert!(!clean.contains("<?xml"));
        assert!(clean.contains("<figure class=\"plot\">\n<svg "));
    }

    #[test]
    fn prolog_stripping() {
        assert_eq!(strip_xml_prolog("<svg/>"), "<svg/>");
        assert_eq!(
            strip_xml_prolog("  <?xml version=\"1.0\"?>\n<svg/>"),
            "<svg/>"
        );
        assert_eq!(
            strip_xml_prolog("<?xml version=\"1.0\"?><!DOCTYPE svg PUBLIC \"x\" \"y\">\n<svg/>"),
            "<svg/>"
        );
    }

    #[test]
    fn report_with_real_plots() {
        use crate::report::plot::{figure_svg_string, svg_string, Axis, Figure, PlotSpec, Series};
        let f: Vec<f64> = (1..=200).map(|i| f64::from(i) * 0.1).collect();
        let mag: Vec<f64> = f.iter().map(|f| -20.0 * (1.0 + f * f).log10()).collect();
        let ph: Vec<f64> = f.iter().map(|f| -f.atan().to_degrees()).collect();
        let panel = |t: &str, y: &str, v: Vec<f64>| PlotSpec {
            title: t.into(),
            x_label: "frequency [Hz]".into(),
            y_label: y.into(),
            x_axis: Axis::Log10,
            series: vec![Series::new("H", f.clone(), v)],
        };
        let bode = Figure {
            title: "Bode".into(),
            panels: vec![
                panel("Magnitude", "|H| [dB]", mag.clone()),
                panel("Phase", "[deg]", ph),
            ],
        };
        let line = PlotSpec::new("Magnitude only", "f [Hz]", "|H| [dB]")
            .with_series(Series::new("a", f.clone(), mag.clone()))
            .with_series(Series::new("b", f, mag.iter().map(|m| m - 3.0).collect()));
        let html = render_html(
            "Run report: \"demo\" <1>",
            &[
                Block::Heading("Summary".into()),
                Block::KeyValues(vec![
                    ("scenario".into(), "demo.toml".into()),
                    ("body RMS acceleration [m/s²]".into(), "0.4213".into()),
                ]),
                Block::Table {
                    headers: vec!["metric".into(), "baseline".into(), "variant".into()],
                    rows: vec![
                        vec!["peak |H|".into(), "1.82".into(), "1.47".into()],
                        vec!["note".into(), "a < b & c".into()],
                    ],
                },
                Block::Heading("Frequency response".into()),
                Block::Svg(figure_svg_string(&bode).expect("bode")),
                Block::Svg(svg_string(&line).expect("line")),
                Block::Heading("Scenario".into()),
                Block::Pre("[vehicle]\nmass = 400.0 # kg\nname = \"<q>\"\n".into()),
            ],
        );
        assert!(foreign_urls(&html).is_empty(), "{:?}", foreign_urls(&html));
        assert_eq!(html.matches("<svg ").count(), 2);
        assert_eq!(
            html.matches("xmlns=\"http://www.w3.org/2000/svg\"").count(),
            2
        );
        assert!(!html.contains("<?xml"));
        assert!(html.contains("<title>Run report: &quot;demo&quot; &lt;1&gt;</title>"));
        assert!(html.contains("name = &quot;&lt;q&gt;&quot;"));
        assert!(html.contains("<td>a &lt; b &amp; c</td>"));
        if let Some(dir) = std::env::var_os("RIDELAB_REPORT_TEST_OUT") {
            let dir = std::path::PathBuf::from(dir);
            std::fs::create_dir_all(&dir).expect("dir");
            std::fs::write(dir.join("report.html"), &html).expect("write html");
        }
    }

    #[test]
    fn deterministic() {
        let blocks = [Block::Heading("a".into()), Block::Pre("b".into())];
        assert_eq!(render_html("t", &blocks), render_html("t", &blocks));
    }
}
