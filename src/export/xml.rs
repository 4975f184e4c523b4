//! A small indenting XML writer: escaped attributes, safe comments, shortest round-trip numbers.

/// An XML document being written, two spaces per level.
#[derive(Debug, Default)]
pub(crate) struct Xml {
    out: String,
    depth: usize,
}

impl Xml {
    /// A document with the XML declaration.
    pub fn new() -> Xml {
        Xml {
            out: "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n".to_string(),
            depth: 0,
        }
    }

    fn indent(&mut self) {
        for _ in 0..self.depth {
            self.out.push_str("  ");
        }
    }

    fn tag(&mut self, name: &str, attrs: &[(&str, String)], end: &str) {
        self.indent();
        self.out.push('<');
        self.out.push_str(name);
        for (k, v) in attrs {
            self.out.push(' ');
            self.out.push_str(k);
            self.out.push_str("=\"");
            self.out.push_str(&escape(v));
            self.out.push('"');
        }
        self.out.push_str(end);
        self.out.push('\n');
    }

    /// `<name attrs>`; the next elements nest inside it until [`Xml::close`].
    pub fn open(&mut self, name: &str, attrs: &[(&str, String)]) {
        self.tag(name, attrs, ">");
        self.depth += 1;
    }

    /// `<name attrs/>`.
    pub fn empty(&mut self, name: &str, attrs: &[(&str, String)]) {
        self.tag(name, attrs, "/>");
    }

    /// `<name>text</name>`, the text escaped.
    pub fn element(&mut self, name: &str, text: &str) {
        self.indent();
        self.out
            .push_str(&format!("<{name}>{}</{name}>\n", escape(text)));
    }

    /// `</name>`.
    pub fn close(&mut self, name: &str) {
        self.depth = self.depth.saturating_sub(1);
        self.indent();
        self.out.push_str("</");
        self.out.push_str(name);
        self.out.push_str(">\n");
    }

    /// `<!-- text -->`, with `--` (not allowed inside a comment) broken up.
    pub fn comment(&mut self, text: &str) {
        let mut safe = clean(text).replace("--", "- -");
        if safe.ends_with('-') {
            safe.push(' ');
        }
        self.indent();
        self.out.push_str("<!-- ");
        self.out.push_str(&safe);
        self.out.push_str(" -->\n");
    }

    /// The document's text.
    pub fn finish(self) -> String {
        self.out
    }
}

/// `text` with the characters XML 1.0 forbids (most C0 controls, U+FFFE, U+FFFF) replaced by U+FFFD.
fn clean(text: &str) -> String {
    text.chars()
        .map(|c| match c {
            '\t' | '\n' | '\r' => c,
            '\u{0}'..='\u{1f}' | '\u{fffe}' | '\u{ffff}' => '\u{fffd}',
            _ => c,
        })
        .collect()
}

/// `text` as an attribute value: cleaned and with `& < > " '` (and line breaks) escaped.
pub(crate) fn escape(text: &str) -> String {
    let mut s = String::with_capacity(text.len());
    for c in clean(text).chars() {
        match c {
            '&' => s.push_str("&amp;"),
            '<' => s.push_str("&lt;"),
            '>' => s.push_str("&gt;"),
            '"' => s.push_str("&quot;"),
            '\'' => s.push_str("&apos;"),
            '\n' => s.push_str("&#10;"),
            '\r' => s.push_str("&#13;"),
            '\t' => s.push_str("&#9;"),
            _ => s.push(c),
        }
    }
    s
}

/// `x` in the shortest decimal form that reads back to the same f64 (−0 written as 0).
pub(crate) fn num(x: f64) -> String {
    if x == 0.0 {
        "0".to_string()
    } else {
        format!("{x}")
    }
}

/// Space-separated numbers.
pub(crate) fn nums(xs: &[f64]) -> String {
    xs.iter().map(|&x| num(x)).collect::<Vec<_>>().join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn attributes_and_comments_are_escaped_and_parse_back() {
        let mut x = Xml::new();
        x.comment("a -- b \u{1} c-");
        x.open("robot", &[("name", "a<b>&\"c' \u{7}".to_string())]);
        x.empty("link", &[("name", "m0".to_string())]);
        x.close("robot");
        let text = x.finish();
        let doc = roxmltree::Document::parse(&text).unwrap();
        let root = doc.root_element();
        assert_eq!(root.attribute("name"), Some("a<b>&\"c' \u{fffd}"));
        assert_eq!(root.children().filter(|n| n.is_element()).count(), 1);
    }

    #[test]
    fn numbers_round_trip_and_have_no_negative_zero() {
        for x in [0.1, 1.0e-8, -2.5, 1.0 / 3.0, 6.02e23] {
            assert_eq!(num(x).parse::<f64>().unwrap().to_bits(), x.to_bits());
        }
        assert_eq!(num(-0.0), "0");
        assert_eq!(nums(&[1.0, -0.0, 0.5]), "1 0 0.5");
    }
}
