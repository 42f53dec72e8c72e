//! The report's page: one self-contained HTML document (styles inline, pictures as inline SVG, no
//! scripts, nothing fetched), its sections in the order a designer reads them, each table and
//! plot made from the [`Study`](super::study::Study). It is also well-formed XML (void elements
//! closed, text escaped), so that a reader — or a test — can parse it with any XML parser.

use std::fmt::{self, Write};

/// Appends formatted text (a `String` takes any).
fn put(out: &mut String, args: fmt::Arguments<'_>) {
    if out.write_fmt(args).is_err() {
        unreachable!("writing to a String does not fail");
    }
}

/// Appends formatted text and a line break.
fn put_line(out: &mut String, args: fmt::Arguments<'_>) {
    put(out, args);
    out.push('\n');
}

/// An HTML page being written.
pub struct Page {
    html: String,
}

/// Text made safe for HTML (`&`, `<`, `>`, `"`).
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            c => out.push(c),
        }
    }
    out
}

/// A number as the report prints it: six significant digits, no exponent for everyday sizes.
pub fn num(x: f64) -> String {
    if !x.is_finite() {
        return "—".into();
    }
    if x == 0.0 {
        return "0".into();
    }
    let magnitude = x.abs().log10().floor();
    if !(-4.0..9.0).contains(&magnitude) {
        return format!("{x:.5e}");
    }
    let decimals = (5.0 - magnitude).max(0.0) as usize;
    let text = format!("{x:.decimals$}");
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    }
}

/// The page's styles: print-friendly, readable on a phone.
const STYLE: &str = "body{font-family:system-ui,-apple-system,'Segoe UI',sans-serif;max-width:60rem;\
margin:2rem auto;padding:0 1rem;color:#222;line-height:1.45}h1{margin-bottom:.2rem}\
h2{border-bottom:1px solid #ccc;padding-bottom:.2rem;margin-top:2.2rem}\
table{border-collapse:collapse;margin:.6rem 0}td,th{border:1px solid #ddd;padding:.25rem .6rem;\
text-align:left}td.n{text-align:right;font-variant-numeric:tabular-nums}th{background:#f4f4f4}\
.note{color:#666;font-size:.92rem}.bad{color:#b00020;font-weight:600}.ok{color:#1b7f3b}\
figure{margin:1rem 0}figcaption{color:#555;font-size:.92rem}svg{max-width:100%;height:auto}\
pre{background:#f7f7f7;border:1px solid #e2e2e2;padding:.8rem;overflow:auto;font-size:.85rem;max-height:30rem}\
.motion{position:relative}.motion>svg{position:absolute;left:0;top:0;opacity:0;\
animation-name:nbar-frame;animation-iteration-count:infinite;animation-timing-function:step-end}\
.motion>svg:first-child{position:relative}\
@media (prefers-reduced-motion:reduce){.motion>svg{animation:none}.motion>svg:first-child{opacity:1}}\
@media print{.motion>svg{animation:none}.motion>svg:first-child{opacity:1}}";

impl Page {
    /// A page titled `title`.
    pub fn new(title: &str) -> Page {
        let mut html = String::with_capacity(1 << 20);
        put(
            &mut html,
            format_args!(
                "<!DOCTYPE html>\n<html xmlns=\"http://www.w3.org/1999/xhtml\" lang=\"en\">\n<head>\n\
             <meta charset=\"utf-8\"/>\n\
             <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\"/>\n\
             <meta name=\"generator\" content=\"nbar {}\"/>\n<title>{}</title>\n<style>{STYLE}</style>\n\
             </head>\n<body>\n",
                env!("CARGO_PKG_VERSION"),
                escape(title)
            ),
        );
        Page { html }
    }

    /// Raw markup (the caller made it safe).
    pub fn raw(&mut self, markup: &str) {
        self.html.push_str(markup);
    }

    /// A heading of `level` with an id for links.
    pub fn heading(&mut self, level: u8, id: &str, text: &str) {
        put_line(
            &mut self.html,
            format_args!("<h{level} id=\"{id}\">{}</h{level}>", escape(text)),
        );
    }

    /// A paragraph of plain text, of class `class` when given.
    pub fn para(&mut self, class: Option<&str>, text: &str) {
        match class {
            Some(c) => {
                put_line(
                    &mut self.html,
                    format_args!("<p class=\"{c}\">{}</p>", escape(text)),
                );
            }
            None => {
                put_line(&mut self.html, format_args!("<p>{}</p>", escape(text)));
            }
        }
    }

    /// A table with a header row; cells that parse as numbers are right-aligned. `id` names it for
    /// readers and tests.
    pub fn table(&mut self, id: &str, header: &[&str], rows: &[Vec<String>]) {
        put(&mut self.html, format_args!("<table id=\"{id}\"><thead><tr>"));
        for h in header {
            put(&mut self.html, format_args!("<th>{}</th>", escape(h)));
        }
        self.html.push_str("</tr></thead><tbody>\n");
        for row in rows {
            self.html.push_str("<tr>");
            for cell in row {
                let numeric = cell.parse::<f64>().is_ok();
                put(
                    &mut self.html,
                    format_args!(
                        "<td{}>{}</td>",
                        if numeric { " class=\"n\"" } else { "" },
                        escape(cell)
                    ),
                );
            }
            self.html.push_str("</tr>\n");
        }
        self.html.push_str("</tbody></table>\n");
    }

    /// A figure: an inline SVG and its caption.
    pub fn figure(&mut self, id: &str, svg: &str, caption: &str) {
        put_line(
            &mut self.html,
            format_args!(
                "<figure id=\"{id}\">{}<figcaption>{}</figcaption></figure>",
                bare_svg(svg),
                escape(caption)
            ),
        );
    }

    /// An animation: `frames` (SVG documents of one size) shown in turn, one period `seconds` long;
    /// the first alone when the reader asks for less motion, and in print.
    pub fn motion(&mut self, id: &str, frames: &[String], seconds: f64, caption: &str) {
        let n = frames.len().max(1);
        let share = 100.0 / n as f64;
        put(
            &mut self.html,
            format_args!(
                "<style>@keyframes nbar-frame{{0%{{opacity:1}}{share:.4}%{{opacity:0}}100%{{opacity:0}}}}</style>\
             <figure id=\"{id}\"><div class=\"motion\">"
            ),
        );
        for (k, f) in frames.iter().enumerate() {
            let svg = bare_svg(f);
            let delay = seconds * k as f64 / n as f64;
            // The style goes on the root element: `<svg` + ` style=…`.
            let styled = svg.replacen(
                "<svg",
                &format!("<svg style=\"animation-duration:{seconds:.3}s;animation-delay:{delay:.3}s\""),
                1,
            );
            self.html.push_str(&styled);
        }
        put_line(
            &mut self.html,
            format_args!("</div><figcaption>{}</figcaption></figure>", escape(caption)),
        );
    }

    /// Preformatted text (the inputs).
    pub fn pre(&mut self, id: &str, text: &str) {
        put_line(
            &mut self.html,
            format_args!("<pre id=\"{id}\">{}</pre>", escape(text)),
        );
    }

    /// The finished document.
    pub fn finish(mut self) -> String {
        self.html.push_str("</body>\n</html>\n");
        self.html
    }
}

/// An SVG document without its XML declaration, to sit inside HTML.
fn bare_svg(svg: &str) -> &str {
    match svg.find("<svg") {
        Some(at) => &svg[at..],
        None => svg,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_and_text_are_written_for_reading() {
        assert_eq!(num(0.0), "0");
        assert_eq!(num(1.5), "1.5");
        assert_eq!(num(123.456789), "123.457");
        assert_eq!(num(-0.000123456), "-0.000123456");
        assert_eq!(num(2.0e-9), "2.00000e-9");
        assert_eq!(num(f64::NAN), "—");
        assert_eq!(escape("a<b & \"c\">"), "a&lt;b &amp; &quot;c&quot;&gt;");
    }
}
