//! Finds where a field path (e.g. `buildings[2].size.x`) sits in RON text.
//!
//! After ron has accepted a file, semantic errors only know field paths. This module
//! re-reads the text with a small tolerant RON scanner that records the byte span of
//! every value, struct field and list element (comments, strings, raw strings and
//! extensions are skipped correctly), then walks the path through that tree. Struct
//! names (`World(...)`, `Box(...)`) are transparent, a path segment may also name an
//! enum variant (`belief.peaks[0]` walks into `Peaks([...])`), and single-value wrappers
//! (`Some(x)`, newtype variants) are stepped through. When a segment is absent (a field
//! left at its default) the deepest node found is used, so the caret points at the
//! enclosing struct. The scanner never panics; on text it cannot read it gives up and
//! issues are reported without a position.

/// Deepest nesting the scanner follows.
const MAX_DEPTH: usize = 256;

#[derive(Debug)]
enum Kind {
    Atom,
    Paren { fields: Vec<(String, Node)>, items: Vec<Node> },
    List(Vec<Node>),
    Map,
}

#[derive(Debug)]
struct Node {
    start: usize,
    end: usize,
    name: Option<String>,
    kind: Kind,
}

/// The span tree of a RON document.
#[derive(Debug)]
pub(crate) struct Tree {
    root: Node,
}

enum Seg<'a> {
    Field(&'a str),
    Index(usize),
}

fn segments(path: &str) -> Vec<Seg<'_>> {
    let mut out = Vec::new();
    for part in path.split('.') {
        let (head, mut rest) = match part.find('[') {
            Some(k) => (&part[..k], &part[k..]),
            None => (part, ""),
        };
        if !head.is_empty() {
            out.push(Seg::Field(head));
        }
        while let Some(stripped) = rest.strip_prefix('[') {
            let Some(close) = stripped.find(']') else {
                break;
            };
            if let Ok(k) = stripped[..close].parse::<usize>() {
                out.push(Seg::Index(k));
            }
            rest = &stripped[close + 1..];
        }
    }
    out
}

impl Tree {
    /// Byte offset of the value at `path`, or of the deepest enclosing value found.
    #[cfg(test)]
    pub(crate) fn locate(&self, path: &str) -> usize {
        self.span(path).0
    }

    /// Byte span (start, end) of the value at `path`, or of the deepest enclosing value found.
    pub(crate) fn span(&self, path: &str) -> (usize, usize) {
        let mut node = &self.root;
        for seg in segments(path) {
            match step(node, &seg, 0) {
                Some(n) => node = n,
                None => break,
            }
        }
        (node.start, node.end.max(node.start))
    }
}

fn step<'n>(node: &'n Node, seg: &Seg<'_>, depth: usize) -> Option<&'n Node> {
    if depth > 4 {
        return None;
    }
    let wrapper = match &node.kind {
        Kind::Paren { fields, items } if fields.is_empty() && items.len() == 1 => Some(&items[0]),
        _ => None,
    };
    match seg {
        Seg::Field(name) => {
            if let Kind::Paren { fields, .. } = &node.kind
                && let Some((_, n)) = fields.iter().find(|(k, _)| k == name)
            {
                return Some(n);
            }
            if node.name.as_deref().is_some_and(|n| n.eq_ignore_ascii_case(name)) {
                return Some(node);
            }
            wrapper.and_then(|w| step(w, seg, depth + 1))
        }
        Seg::Index(k) => match &node.kind {
            Kind::List(items) => items.get(*k),
            Kind::Paren { items, .. } => match wrapper {
                Some(w) if matches!(w.kind, Kind::List(_)) || w.name.is_some() => step(w, seg, depth + 1),
                _ => items.get(*k),
            },
            _ => None,
        },
    }
}

/// Scans RON text; None when the text is not RON the scanner understands.
pub(crate) fn parse(text: &str) -> Option<Tree> {
    let mut p = Scanner { s: text.as_bytes(), i: 0 };
    p.skip_ws();
    // Extensions: #![enable(...)]
    while p.peek() == Some(b'#') {
        while let Some(c) = p.peek() {
            p.i += 1;
            if c == b']' {
                break;
            }
        }
        p.skip_ws();
    }
    let root = p.value(0)?;
    Some(Tree { root })
}

struct Scanner<'a> {
    s: &'a [u8],
    i: usize,
}

fn is_ident_start(c: u8) -> bool {
    c.is_ascii_alphabetic() || c == b'_'
}

fn is_ident_char(c: u8) -> bool {
    c.is_ascii_alphanumeric() || c == b'_' || c >= 0x80
}

impl Scanner<'_> {
    fn peek(&self) -> Option<u8> {
        self.s.get(self.i).copied()
    }
    fn peek_at(&self, k: usize) -> Option<u8> {
        self.s.get(self.i + k).copied()
    }

    fn skip_ws(&mut self) {
        loop {
            match self.peek() {
                Some(c) if c.is_ascii_whitespace() => self.i += 1,
                Some(b'/') if self.peek_at(1) == Some(b'/') => {
                    while let Some(c) = self.peek() {
                        self.i += 1;
                        if c == b'\n' {
                            break;
                        }
                    }
                }
                Some(b'/') if self.peek_at(1) == Some(b'*') => {
                    self.i += 2;
                    let mut level = 1usize;
                    while level > 0 {
                        match (self.peek(), self.peek_at(1)) {
                            (None, _) => return,
                            (Some(b'*'), Some(b'/')) => {
                                level -= 1;
                                self.i += 2;
                            }
                            (Some(b'/'), Some(b'*')) => {
                                level += 1;
                                self.i += 2;
                            }
                            _ => self.i += 1,
                        }
                    }
                }
                _ => return,
            }
        }
    }

    fn ident(&mut self) -> String {
        let start = self.i;
        if self.peek() == Some(b'r') && self.peek_at(1) == Some(b'#') {
            self.i += 2;
        }
        while self.peek().is_some_and(is_ident_char) {
            self.i += 1;
        }
        let raw = String::from_utf8_lossy(&self.s[start..self.i]).into_owned();
        raw.strip_prefix("r#").map(str::to_string).unwrap_or(raw)
    }

    fn string(&mut self) -> Option<()> {
        // At the opening quote.
        self.i += 1;
        loop {
            match self.peek()? {
                b'\\' => self.i += 2,
                b'"' => {
                    self.i += 1;
                    return Some(());
                }
                _ => self.i += 1,
            }
        }
    }

    fn is_raw_string_start(&self) -> bool {
        let mut k = 1;
        while self.peek_at(k) == Some(b'#') {
            k += 1;
        }
        self.peek_at(k) == Some(b'"')
    }

    fn raw_string(&mut self) -> Option<()> {
        // At 'r'.
        self.i += 1;
        let mut hashes = 0usize;
        while self.peek() == Some(b'#') {
            hashes += 1;
            self.i += 1;
        }
        if self.peek() != Some(b'"') {
            return None;
        }
        self.i += 1;
        loop {
            let c = self.peek()?;
            self.i += 1;
            if c == b'"' && (0..hashes).all(|k| self.peek_at(k) == Some(b'#')) {
                self.i += hashes;
                return Some(());
            }
        }
    }

    fn char_lit(&mut self) -> Option<()> {
        self.i += 1;
        loop {
            match self.peek()? {
                b'\\' => self.i += 2,
                b'\'' => {
                    self.i += 1;
                    return Some(());
                }
                _ => self.i += 1,
            }
        }
    }

    fn value(&mut self, depth: usize) -> Option<Node> {
        if depth > MAX_DEPTH {
            return None;
        }
        self.skip_ws();
        let start = self.i;
        let c = self.peek()?;
        match c {
            b'(' => self.paren(start, None, depth),
            b'[' => {
                self.i += 1;
                let mut items = Vec::new();
                loop {
                    self.skip_ws();
                    match self.peek()? {
                        b']' => {
                            self.i += 1;
                            return Some(Node { start, end: self.i, name: None, kind: Kind::List(items) });
                        }
                        b',' => self.i += 1,
                        _ => {
                            let before = self.i;
                            items.push(self.value(depth + 1)?);
                            if self.i == before {
                                return None;
                            }
                        }
                    }
                }
            }
            b'{' => {
                self.i += 1;
                loop {
                    self.skip_ws();
                    match self.peek()? {
                        b'}' => {
                            self.i += 1;
                            return Some(Node { start, end: self.i, name: None, kind: Kind::Map });
                        }
                        b',' | b':' => self.i += 1,
                        _ => {
                            let before = self.i;
                            self.value(depth + 1)?;
                            if self.i == before {
                                return None;
                            }
                        }
                    }
                }
            }
            b'"' => {
                self.string()?;
                Some(Node { start, end: self.i, name: None, kind: Kind::Atom })
            }
            b'\'' => {
                self.char_lit()?;
                Some(Node { start, end: self.i, name: None, kind: Kind::Atom })
            }
            b'r' if self.is_raw_string_start() => {
                self.raw_string()?;
                Some(Node { start, end: self.i, name: None, kind: Kind::Atom })
            }
            b'b' if self.peek_at(1) == Some(b'"') => {
                self.i += 1;
                self.string()?;
                Some(Node { start, end: self.i, name: None, kind: Kind::Atom })
            }
            b'b' if self.peek_at(1) == Some(b'\'') => {
                self.i += 1;
                self.char_lit()?;
                Some(Node { start, end: self.i, name: None, kind: Kind::Atom })
            }
            c if is_ident_start(c) => {
                let name = self.ident();
                self.skip_ws();
                if self.peek() == Some(b'(') {
                    self.paren(start, Some(name), depth)
                } else {
                    Some(Node { start, end: self.i, name: Some(name), kind: Kind::Atom })
                }
            }
            c if c == b'-' || c == b'+' || c == b'.' || c.is_ascii_digit() => {
                self.i += 1;
                while self.peek().is_some_and(|c| c.is_ascii_alphanumeric() || matches!(c, b'.' | b'_' | b'+' | b'-')) {
                    // A sign only continues a number right after an exponent marker.
                    if matches!(self.peek(), Some(b'+') | Some(b'-'))
                        && !matches!(self.s.get(self.i.wrapping_sub(1)), Some(b'e') | Some(b'E'))
                    {
                        break;
                    }
                    self.i += 1;
                }
                Some(Node { start, end: self.i, name: None, kind: Kind::Atom })
            }
            _ => None,
        }
    }

    fn paren(&mut self, start: usize, name: Option<String>, depth: usize) -> Option<Node> {
        // At '('.
        self.i += 1;
        let mut fields = Vec::new();
        let mut items = Vec::new();
        loop {
            self.skip_ws();
            match self.peek()? {
                b')' => {
                    self.i += 1;
                    return Some(Node { start, end: self.i, name, kind: Kind::Paren { fields, items } });
                }
                b',' => self.i += 1,
                c => {
                    if is_ident_start(c) {
                        // `ident :` is a field; anything else is a value.
                        let save = self.i;
                        let key = self.ident();
                        self.skip_ws();
                        if self.peek() == Some(b':') {
                            self.i += 1;
                            let v = self.value(depth + 1)?;
                            fields.push((key, v));
                            continue;
                        }
                        self.i = save;
                    }
                    let before = self.i;
                    items.push(self.value(depth + 1)?);
                    if self.i == before {
                        return None;
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_nested_fields_and_elements() {
        let text = "// c\nWorld(\n  a: [ (x: 1, y: 2), (x: 3, y: /* y */ 4) ],\n  b: Some(5),\n  c: Peaks([(s: \"(]\")]),\n)";
        let t = parse(text).unwrap();
        assert_eq!(&text[t.locate("a[1].y")..t.locate("a[1].y") + 1], "4");
        assert_eq!(&text[t.locate("a[0]")..t.locate("a[0]") + 2], "(x");
        assert_eq!(&text[t.locate("b")..t.locate("b") + 4], "Some");
        assert_eq!(&text[t.locate("c.peaks[0].s")..t.locate("c.peaks[0].s") + 1], "\"");
        assert_eq!(&text[t.locate("c[0].s")..t.locate("c[0].s") + 1], "\"");
        // A missing field falls back to the enclosing value.
        assert_eq!(t.locate("a[1].z"), t.locate("a[1]"));
    }
}
