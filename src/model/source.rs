//! A TOML source file kept with its text, so that errors can name the line of a key.

use std::path::{Path, PathBuf};

use crate::error::{Error, Location};

/// One segment of a key path.
#[derive(Debug, Clone, PartialEq)]
pub enum Seg {
    Key(String),
    Index(usize),
}

/// A key path such as `case[1].controller.kp`.
pub type KeyPath = Vec<Seg>;

/// Render a key path the way a user writes it.
pub fn render(path: &[Seg]) -> String {
    let mut s = String::new();
    for seg in path {
        match seg {
            Seg::Key(k) => {
                if !s.is_empty() {
                    s.push('.');
                }
                s.push_str(k);
            }
            Seg::Index(i) => s.push_str(&format!("[{i}]")),
        }
    }
    s
}

/// Parse `a.b[2].c` into a key path.
pub fn parse_path(s: &str) -> KeyPath {
    let mut out = Vec::new();
    for part in s.split('.') {
        let mut rest = part;
        if let Some(i) = rest.find('[') {
            out.push(Seg::Key(rest[..i].to_string()));
            rest = &rest[i..];
            while let Some(end) = rest.find(']') {
                if let Ok(n) = rest[1..end].parse() {
                    out.push(Seg::Index(n));
                }
                rest = &rest[end + 1..];
                if !rest.starts_with('[') {
                    break;
                }
            }
        } else {
            out.push(Seg::Key(rest.to_string()));
        }
    }
    out
}

/// A TOML file's text and its span-preserving parse.
pub struct Source {
    pub path: PathBuf,
    pub text: String,
    doc: Option<toml_edit::ImDocument<String>>,
}

impl Source {
    /// Read and syntax-check a TOML file.
    pub fn read(path: &Path) -> Result<(Self, toml::Table), Error> {
        let text = crate::inputs::read_to_string(path)
            .map_err(|e| Error::input(Location::file(path), format!("cannot read: {e}")))?;
        Self::from_text(path, text)
    }

    pub fn from_text(path: &Path, text: String) -> Result<(Self, toml::Table), Error> {
        let table: toml::Table = toml::from_str(&text).map_err(|e| {
            let line = e.span().map(|s| line_of_offset(&text, s.start));
            Error::input(
                Location::file(path).with_line(line),
                format!("malformed TOML: {}", e.message()),
            )
        })?;
        let doc = toml_edit::ImDocument::parse(text.clone()).ok();
        Ok((
            Source {
                path: path.to_path_buf(),
                text,
                doc,
            },
            table,
        ))
    }

    /// The 1-based line where the key path is written, or of its nearest written parent.
    pub fn line(&self, path: &[Seg]) -> Option<usize> {
        let doc = self.doc.as_ref()?;
        let mut best = None;
        let mut cur = Node::Table(doc.as_table());
        for seg in path {
            let (next, span) = match (cur, seg) {
                (Node::Table(t), Seg::Key(k)) => match t.get(k) {
                    Some(item) => (
                        Node::from_item(item),
                        t.key(k).and_then(|k| k.span()).or_else(|| item.span()),
                    ),
                    None => break,
                },
                (Node::Inline(t), Seg::Key(k)) => match t.get(k) {
                    Some(v) => (
                        Node::from_value(v),
                        t.key(k).and_then(|k| k.span()).or_else(|| v.span()),
                    ),
                    None => break,
                },
                (Node::Tables(a), Seg::Index(i)) => match a.get(*i) {
                    Some(t) => (Node::Table(t), t.span()),
                    None => break,
                },
                (Node::Array(a), Seg::Index(i)) => match a.get(*i) {
                    Some(v) => (Node::from_value(v), v.span()),
                    None => break,
                },
                _ => break,
            };
            if let Some(s) = span {
                best = Some(line_of_offset(&self.text, s.start));
            }
            cur = next;
        }
        best
    }

    /// An input error at a key path.
    pub fn error(&self, path: &[Seg], msg: impl Into<String>) -> Error {
        Error::input(
            Location::file(&self.path)
                .with_line(self.line(path))
                .with_element(render(path)),
            msg,
        )
    }
}

#[derive(Clone, Copy)]
enum Node<'a> {
    Table(&'a toml_edit::Table),
    Inline(&'a toml_edit::InlineTable),
    Tables(&'a toml_edit::ArrayOfTables),
    Array(&'a toml_edit::Array),
    Leaf,
}

impl<'a> Node<'a> {
    fn from_item(item: &'a toml_edit::Item) -> Self {
        match item {
            toml_edit::Item::Table(t) => Node::Table(t),
            toml_edit::Item::ArrayOfTables(a) => Node::Tables(a),
            toml_edit::Item::Value(v) => Node::from_value(v),
            toml_edit::Item::None => Node::Leaf,
        }
    }
    fn from_value(v: &'a toml_edit::Value) -> Self {
        match v {
            toml_edit::Value::InlineTable(t) => Node::Inline(t),
            toml_edit::Value::Array(a) => Node::Array(a),
            _ => Node::Leaf,
        }
    }
}

/// The 1-based line of byte `offset` in `text`.
pub(crate) fn line_of_offset(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())]
        .bytes()
        .filter(|&b| b == b'\n')
        .count()
        + 1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_of_keys() {
        let text = "name = \"x\"\n[model]\ntype = \"q\"\nmass = 3\n\n[[case]]\nname = \"a\"\n[[case]]\nname = \"b\"\ncontroller = { type = \"pid\", kp = 1 }\n";
        let (src, _) = Source::from_text(Path::new("s.toml"), text.to_string()).unwrap();
        assert_eq!(src.line(&parse_path("model.mass")), Some(4));
        assert_eq!(src.line(&parse_path("case[1].controller.kp")), Some(10));
        assert_eq!(src.line(&parse_path("case[1].name")), Some(9));
        assert_eq!(src.line(&parse_path("model.missing")), Some(2));
        assert_eq!(
            render(&parse_path("case[1].controller.kp")),
            "case[1].controller.kp"
        );
    }

    #[test]
    fn syntax_error_names_line() {
        let e = Source::from_text(Path::new("s.toml"), "a = 1\nb = = 2\n".into())
            .err()
            .unwrap();
        let msg = e.to_string();
        assert!(msg.starts_with("s.toml:2"), "{msg}");
    }
}
