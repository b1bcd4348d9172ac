//! Errors of world loading: I/O, syntax (with file:line:column and a caret) and the
//! list of semantic issues, each naming its field path.

use std::fmt;
use thiserror::Error;

/// A 1-based line and column (columns count characters, not bytes).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Location {
    /// Line, from 1.
    pub line: usize,
    /// Column in characters, from 1.
    pub column: usize,
}

impl Location {
    /// The location of a byte offset in `text` (clamped to the text, snapped to a char boundary).
    pub fn from_offset(text: &str, offset: usize) -> Self {
        let mut off = offset.min(text.len());
        while off > 0 && !text.is_char_boundary(off) {
            off -= 1;
        }
        let before = &text[..off];
        let line = 1 + before.bytes().filter(|&b| b == b'\n').count();
        let line_start = before.rfind('\n').map_or(0, |k| k + 1);
        let column = 1 + before[line_start..].chars().count();
        Self { line, column }
    }

    /// The byte offset of this location in `text` (clamped to the text).
    pub fn to_offset(self, text: &str) -> usize {
        let mut off = 0usize;
        for _ in 1..self.line {
            match text[off..].find('\n') {
                Some(k) => off += k + 1,
                None => return text.len(),
            }
        }
        let line_end = text[off..].find('\n').map_or(text.len(), |k| off + k);
        let line = &text[off..line_end];
        let col = self.column.saturating_sub(1);
        off + line.char_indices().nth(col).map_or(line.len(), |(k, _)| k)
    }
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}", self.line, self.column)
    }
}

/// Characters of context kept on each side of the column in a snippet (long lines are clipped).
pub const SNIPPET_CONTEXT: usize = 100;

/// The source line holding byte `offset`, with a caret line under it (`width` carets, at least
/// 1). Lines longer than the window are clipped to [`SNIPPET_CONTEXT`] characters around the
/// column (marked with `...`), so a huge one-line file never makes a huge message.
pub fn snippet(text: &str, offset: usize, width: usize) -> String {
    let loc = Location::from_offset(text, offset);
    let off = loc.to_offset(text);
    let line_start = text[..off].rfind('\n').map_or(0, |k| k + 1);
    let line_end = text[off..].find('\n').map_or(text.len(), |k| off + k);
    let line = text[line_start..line_end].trim_end_matches('\r');
    let gutter = loc.line.to_string();
    let pad = " ".repeat(gutter.len());
    let col = loc.column - 1;
    let first = col.saturating_sub(SNIPPET_CONTEXT);
    let shown: String = line.chars().skip(first).take(2 * SNIPPET_CONTEXT).collect();
    let total = line.chars().count();
    let (pre, post) = (if first > 0 { "..." } else { "" }, if first + 2 * SNIPPET_CONTEXT < total { "..." } else { "" });
    // Keep tabs so the caret lines up under tab-indented text.
    let lead: String =
        pre.chars().map(|_| ' ').chain(line.chars().skip(first).take(col - first).map(|c| if c == '\t' { '\t' } else { ' ' })).collect();
    let avail = shown.chars().count().saturating_sub(col - first).max(1);
    let carets = "^".repeat(width.clamp(1, avail));
    format!("{pad} |\n{gutter} | {pre}{shown}{post}\n{pad} | {lead}{carets}")
}

/// One semantic problem of a world: the field path, what is wrong, and where it is in the file.
#[derive(Clone, Debug, PartialEq)]
pub struct Issue {
    /// Field path in the file, e.g. `buildings[2].size.x`.
    pub path: String,
    /// What is wrong and what to change.
    pub message: String,
    /// Line and column of the field in the source text, when known.
    pub location: Option<Location>,
    /// The source line with a caret under the field, when known.
    pub snippet: Option<String>,
}

impl Issue {
    /// An issue at a field path, not yet located in the text.
    pub fn new(path: impl Into<String>, message: impl Into<String>) -> Self {
        Self { path: path.into(), message: message.into(), location: None, snippet: None }
    }

    /// Maps a planner error to an issue under `prefix` (e.g. `planner` -> `planner.alpha`).
    pub fn from_planner(prefix: &str, e: &sarbox_planner::PlannerError) -> Self {
        match e {
            sarbox_planner::PlannerError::Param { name, why } => {
                let path = if prefix.is_empty() { name.clone() } else { format!("{prefix}.{name}") };
                Issue::new(path, why.clone())
            }
            other => Issue::new(prefix, other.to_string()),
        }
    }
}

impl fmt::Display for Issue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.location {
            Some(l) => write!(f, "{l}: `{}`: {}", self.path, self.message)?,
            None => write!(f, "`{}`: {}", self.path, self.message)?,
        }
        if let Some(s) = &self.snippet {
            write!(f, "\n{s}")?;
        }
        Ok(())
    }
}

/// Everything that can go wrong when reading a world.
#[derive(Debug, Error)]
pub enum WorldError {
    /// The file could not be read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The path as given.
        path: String,
        /// The operating-system error.
        #[source]
        source: std::io::Error,
    },
    /// The input is larger than the loader accepts.
    #[error("{source_name}: the file has {bytes} bytes; the limit is {limit}")]
    TooLarge {
        /// File name.
        source_name: String,
        /// Size of the input.
        bytes: u64,
        /// The limit.
        limit: u64,
    },
    /// RON syntax or type error (unknown field, wrong type, missing field, ...).
    #[error("{source_name}:{location}: error: {message}\n{snippet}")]
    Syntax {
        /// File name.
        source_name: String,
        /// Where the parser stopped.
        location: Location,
        /// The parser's message.
        message: String,
        /// The offending line with a caret under the column.
        snippet: String,
    },
    /// The file parsed, but some values are not acceptable; every problem found is listed.
    #[error("{source_name}: {} problem(s) found:\n{}", issues.len(), render_issues(source_name, issues))]
    Invalid {
        /// File name.
        source_name: String,
        /// All problems, in the order the checks found them.
        issues: Vec<Issue>,
    },
    /// The world could not be written back as RON.
    #[error("cannot serialise the world: {message}")]
    Serialize {
        /// The serialiser's message.
        message: String,
    },
}

fn render_issues(source_name: &str, issues: &[Issue]) -> String {
    issues.iter().map(|i| format!("{source_name}:{i}")).collect::<Vec<_>>().join("\n")
}

impl WorldError {
    /// The semantic issues (empty for other kinds of error).
    pub fn issues(&self) -> &[Issue] {
        match self {
            WorldError::Invalid { issues, .. } => issues,
            _ => &[],
        }
    }
    /// The field paths of the semantic issues, in order.
    pub fn paths(&self) -> Vec<&str> {
        self.issues().iter().map(|i| i.path.as_str()).collect()
    }
    /// The line and column of a syntax error, or of the first located semantic issue.
    pub fn location(&self) -> Option<Location> {
        match self {
            WorldError::Syntax { location, .. } => Some(*location),
            WorldError::Invalid { issues, .. } => issues.iter().find_map(|i| i.location),
            _ => None,
        }
    }
}

/// Builds a [`WorldError::Syntax`] from ron's spanned error.
pub(crate) fn syntax(text: &str, source_name: &str, e: &ron::error::SpannedError) -> WorldError {
    let start = Location { line: e.span.start.line.max(1), column: e.span.start.col.max(1) };
    let off = start.to_offset(text);
    // Re-derive the location from the clamped offset so it always points into the text.
    let location = Location::from_offset(text, off);
    let width = if e.span.end.line == e.span.start.line { e.span.end.col.saturating_sub(e.span.start.col) } else { 1 };
    let mut message = e.code.to_string();
    if matches!(e.code, ron::Error::IntegerOutOfBounds) {
        // RON names neither the field nor its range: name the field the number belongs to.
        let field = field_before(text, off);
        let range = match field.as_deref() {
            Some("grid_n") => format!("1 to {} (sarbox_planner::grid::MAX_GRID_N)", sarbox_planner::grid::MAX_GRID_N),
            _ => "a non-negative whole number that fits the field's type".to_string(),
        };
        message = match field {
            Some(f) => format!("`{f}`: the number is out of range; `{f}` takes {range}"),
            None => format!("{message}: expected {range}"),
        };
    }
    if message.starts_with("this list has more than")
        && let Some(field) = list_field_before(text, off)
    {
        message = format!("`{field}`: {message}");
    }
    WorldError::Syntax { source_name: source_name.to_string(), location, message, snippet: snippet(text, off, width.max(1)) }
}

/// The field whose list `[` encloses byte `off` (`buildings` in `buildings: [ ... ]`), if any.
fn list_field_before(text: &str, off: usize) -> Option<String> {
    let bytes = text.as_bytes();
    let mut depth = 0usize;
    let mut k = off.min(bytes.len());
    while k > 0 {
        k -= 1;
        match bytes[k] {
            b']' => depth += 1,
            b'[' if depth > 0 => depth -= 1,
            b'[' => return field_before(text, k),
            _ => {}
        }
    }
    None
}

/// The identifier of the `name:` that precedes byte `off` on its line, if any.
fn field_before(text: &str, off: usize) -> Option<String> {
    let before = text.get(..off)?;
    let line = before.rsplit('\n').next()?;
    let colon = line.rfind(':')?;
    let name: String = line[..colon].trim_end().chars().rev().take_while(|c| c.is_alphanumeric() || *c == '_').collect();
    (!name.is_empty()).then(|| name.chars().rev().collect())
}
