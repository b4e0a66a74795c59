//! The one error shape every file reader in orbitrig reports: `file:key: problem (value)`.

use std::fmt;
use std::path::{Path, PathBuf};

/// A problem found in a configuration, scenario or plan file.
///
/// Displayed as `file:key: problem (value)`, so an operator can go straight to the line;
/// a problem of the whole file (missing, empty, unreadable) has no key: `file: problem`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub struct ConfigError {
    /// The file the value came from.
    pub file: PathBuf,
    /// Dotted key path inside the file (`joints.limits.q_max_deg[2]`), or `line L col C`
    /// for syntax errors where no key is known; empty for the file as a whole.
    pub key: String,
    /// What is wrong, in plain words.
    pub problem: String,
    /// The offending value as text (empty when there is none).
    pub value: String,
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.key.is_empty() {
            write!(f, "{}: {}", self.file.display(), self.problem)?;
        } else {
            write!(f, "{}:{}: {}", self.file.display(), self.key, self.problem)?;
        }
        if !self.value.is_empty() {
            write!(f, " ({})", self.value)?;
        }
        Ok(())
    }
}

impl ConfigError {
    /// A problem with a named key.
    pub fn new(
        file: &Path,
        key: impl Into<String>,
        problem: impl Into<String>,
        value: impl fmt::Display,
    ) -> Self {
        Self { file: file.to_path_buf(), key: key.into(), problem: problem.into(), value: value.to_string() }
    }

    /// The file could not be read at all: the common causes in plain words (a relative
    /// path also names the working directory it was looked for from), else the OS's.
    pub fn io(file: &Path, err: &std::io::Error) -> Self {
        use std::io::ErrorKind;
        let problem = match err.kind() {
            ErrorKind::NotFound => "no such file".to_string(),
            ErrorKind::PermissionDenied => "permission denied".to_string(),
            ErrorKind::IsADirectory => "is a directory, not a file".to_string(),
            _ => format!("cannot read file: {err}"),
        };
        let problem = match std::env::current_dir() {
            Ok(cwd) if file.is_relative() && err.kind() == ErrorKind::NotFound => {
                format!("{problem} (relative to the working directory {})", cwd.display())
            }
            _ => problem,
        };
        Self::new(file, "", problem, "")
    }

    /// A TOML syntax or schema error, located by line and column and, where the span
    /// covers a key or value, naming it.
    pub fn toml(file: &Path, text: &str, err: &toml::de::Error) -> Self {
        let (key, value) = match err.span() {
            Some(span) => {
                let (line, col) = line_col(text, span.start);
                let snippet = text.get(span.clone()).unwrap_or("").trim();
                let snippet: String = snippet.chars().take(60).collect();
                (format!("line {line} col {col}"), snippet)
            }
            None => ("-".to_string(), String::new()),
        };
        Self::new(file, key, err.message().trim().to_string(), value)
    }

    /// A JSON syntax or schema error, located by line and column.
    pub fn json(file: &Path, err: &serde_json::Error) -> Self {
        // serde_json counts columns from 1 but reports 0 for an error at a line's start,
        // and repeats the position in its message.
        let message = err.to_string();
        let position = format!(" at line {} column {}", err.line(), err.column());
        let problem = message.strip_suffix(&position).unwrap_or(&message).to_string();
        Self::new(file, format!("line {} col {}", err.line(), err.column().max(1)), problem, "")
    }
}

/// 1-based line and column of a byte offset.
fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |s| s.chars().count()) + 1;
    (line, col)
}

/// Collects the checks of one file so a validator can name the key of each problem.
#[derive(Debug)]
pub struct Validator<'a> {
    file: &'a Path,
}

impl<'a> Validator<'a> {
    /// Checks values read from `file`.
    pub fn new(file: &'a Path) -> Self {
        Self { file }
    }

    /// The file being checked.
    pub fn file(&self) -> &Path {
        self.file
    }

    /// An error for `key`.
    pub fn error(&self, key: &str, problem: &str, value: impl fmt::Display) -> ConfigError {
        ConfigError::new(self.file, key, problem, value)
    }

    /// `value` must be a finite number.
    pub fn finite(&self, key: &str, value: f64) -> Result<f64, ConfigError> {
        if value.is_finite() { Ok(value) } else { Err(self.error(key, "must be a finite number", value)) }
    }

    /// `value` must be finite and strictly positive.
    pub fn positive(&self, key: &str, value: f64) -> Result<f64, ConfigError> {
        self.finite(key, value)?;
        if value > 0.0 { Ok(value) } else { Err(self.error(key, "must be > 0", value)) }
    }

    /// `value` must be finite and not negative.
    pub fn non_negative(&self, key: &str, value: f64) -> Result<f64, ConfigError> {
        self.finite(key, value)?;
        if value >= 0.0 { Ok(value) } else { Err(self.error(key, "must be >= 0", value)) }
    }

    /// `value` must be finite and inside `[lo, hi]`.
    pub fn in_range(&self, key: &str, value: f64, lo: f64, hi: f64) -> Result<f64, ConfigError> {
        self.finite(key, value)?;
        if (lo..=hi).contains(&value) {
            Ok(value)
        } else {
            Err(self.error(key, &format!("must be in [{lo}, {hi}]"), value))
        }
    }

    /// An optional count: `default` when absent, else it must lie in `[lo, hi]`.
    pub fn count_or(
        &self,
        key: &str,
        x: Option<u32>,
        lo: u32,
        hi: u32,
        default: usize,
    ) -> Result<usize, ConfigError> {
        match x {
            None => Ok(default),
            Some(n) if (lo..=hi).contains(&n) => Ok(n as usize),
            Some(n) => Err(self.error(key, &format!("must be in [{lo}, {hi}]"), n)),
        }
    }

    /// Every element of an array must be finite; returns the array.
    pub fn finite_array<const N: usize>(&self, key: &str, values: [f64; N]) -> Result<[f64; N], ConfigError> {
        for (i, v) in values.iter().enumerate() {
            self.finite(&format!("{key}[{i}]"), *v)?;
        }
        Ok(values)
    }
}

/// Reads a whole file, mapping I/O failures to a [`ConfigError`]. Every file orbitrig
/// reads has required keys, so an empty one (nothing but white space) is named as such
/// rather than by the first key it lacks.
pub fn read_file(file: &Path) -> Result<String, ConfigError> {
    let bytes = std::fs::read(file).map_err(|e| ConfigError::io(file, &e))?;
    if bytes.iter().all(u8::is_ascii_whitespace) {
        let size = if bytes.is_empty() {
            "0 bytes".to_string()
        } else {
            format!("{} bytes of white space", bytes.len())
        };
        return Err(ConfigError::new(file, "", format!("empty file ({size})"), ""));
    }
    String::from_utf8(bytes).map_err(|e| {
        // Locate the first byte that is not UTF-8 like a syntax error.
        let at = e.utf8_error().valid_up_to();
        let bytes = e.as_bytes();
        let text = std::str::from_utf8(&bytes[..at]).unwrap_or("");
        let (line, col) = line_col(text, at);
        ConfigError::new(
            file,
            format!("line {line} col {col}"),
            "not UTF-8 text",
            format!("byte 0x{:02x}", bytes[at]),
        )
    })
}

/// An error and its causes as one line, `error: cause: cause`, like anyhow's `{:#}`, but
/// without a cause whose text the line already ends with: a `thiserror` variant displayed
/// as `"context: {0}"` that also names `{0}` as its source would otherwise print it twice.
pub fn error_chain_text(err: &(dyn std::error::Error + 'static)) -> String {
    let mut text = err.to_string();
    let mut cause = err.source();
    while let Some(c) = cause {
        let t = c.to_string();
        if !text.ends_with(&t) {
            text.push_str(": ");
            text.push_str(&t);
        }
        cause = c.source();
    }
    text
}

/// `text` shortened to at most `max_bytes` bytes of UTF-8 for a fixed-size message field:
/// unchanged if it fits, else cut after the last whole word that leaves room for "…" and
/// ended with it (a text without a space is cut at a character boundary).
pub fn cut_at_word(text: &str, max_bytes: usize) -> std::borrow::Cow<'_, str> {
    const ELLIPSIS: &str = "…";
    if text.len() <= max_bytes {
        return text.into();
    }
    let mut end = max_bytes.saturating_sub(ELLIPSIS.len());
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    // Mid-word unless the cut falls on white space: back to the space before the word.
    if !text[end..].starts_with(char::is_whitespace)
        && let Some(space) = text[..end].rfind(char::is_whitespace)
    {
        end = space;
    }
    let kept = text[..end].trim_end_matches(|c: char| c.is_whitespace() || ",;:".contains(c));
    format!("{kept}{ELLIPSIS}").into()
}

/// Parses TOML text into `T`, mapping syntax and schema errors to a [`ConfigError`].
pub fn parse_toml<T: serde::de::DeserializeOwned>(file: &Path, text: &str) -> Result<T, ConfigError> {
    toml::from_str(text).map_err(|e| ConfigError::toml(file, text, &e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_has_file_key_problem_value() {
        let e = ConfigError::new(Path::new("a.toml"), "joints.q_max_deg[1]", "must be > 0", -3.0);
        assert_eq!(e.to_string(), "a.toml:joints.q_max_deg[1]: must be > 0 (-3)");
    }

    #[test]
    fn toml_error_names_line_and_key() {
        #[derive(Debug, serde::Deserialize)]
        #[serde(deny_unknown_fields)]
        #[allow(dead_code)]
        struct S {
            a: f64,
        }
        let text = "a = 1.0\nbogus = 2\n";
        let err = parse_toml::<S>(Path::new("s.toml"), text).unwrap_err();
        let msg = err.to_string();
        assert!(msg.starts_with("s.toml:line 2 col 1:"), "{msg}");
        assert!(msg.contains("bogus"), "{msg}");
    }

    #[test]
    fn whole_file_problems_have_no_key_and_plain_words() {
        let dir = tempfile::tempdir().unwrap();
        let missing = dir.path().join("missing.toml");
        let e = read_file(&missing).unwrap_err().to_string();
        assert_eq!(e, format!("{}: no such file", missing.display()));
        let e = read_file(Path::new("surely/not/here.toml")).unwrap_err().to_string();
        assert!(
            e.starts_with("surely/not/here.toml: no such file (relative to the working directory /"),
            "{e}"
        );
        let empty = dir.path().join("empty.json");
        std::fs::write(&empty, "").unwrap();
        assert_eq!(
            read_file(&empty).unwrap_err().to_string(),
            format!("{}: empty file (0 bytes)", empty.display())
        );
        std::fs::write(&empty, " \n\t\n").unwrap();
        assert!(read_file(&empty).unwrap_err().to_string().ends_with("empty file (4 bytes of white space)"));
        let e = read_file(dir.path()).unwrap_err().to_string();
        assert!(e.ends_with(": is a directory, not a file"), "{e}");
    }

    #[test]
    fn error_chain_text_names_each_cause_once() {
        #[derive(Debug, thiserror::Error)]
        #[error("inner problem")]
        struct Inner;
        #[derive(Debug, thiserror::Error)]
        enum Outer {
            #[error("context: {0}")]
            Repeats(#[from] Inner),
            #[error("context")]
            Names(#[source] Inner),
        }
        assert_eq!(error_chain_text(&Outer::Repeats(Inner)), "context: inner problem");
        assert_eq!(error_chain_text(&Outer::Names(Inner)), "context: inner problem");
    }

    #[test]
    fn cut_at_word_ends_at_a_whole_word_with_an_ellipsis() {
        assert_eq!(cut_at_word("short enough", 12), "short enough");
        assert_eq!(cut_at_word("the plan misses two constraints", 20), "the plan misses…");
        assert_eq!(cut_at_word("limits: velocity; acceleration", 24), "limits: velocity…");
        // Cut on a space: the word before it is whole.
        assert_eq!(cut_at_word("abc def ghi", 10), "abc def…");
        assert_eq!(cut_at_word("/a/very/long/path/without/spaces", 12), "/a/very/l…");
        // Never more bytes than allowed, never half a character.
        for max in 3..40 {
            let t = cut_at_word("γ_M excursions: ω and τ beyond the band ±γ", max);
            assert!(t.len() <= max, "{max}: {t}");
        }
    }

    #[test]
    fn validator_rejects_nan_and_out_of_range() {
        let v = Validator::new(Path::new("r.toml"));
        assert!(v.finite("x", f64::NAN).is_err());
        assert!(v.positive("x", 0.0).is_err());
        assert!(v.in_range("x", 5.0, 0.0, 1.0).unwrap_err().to_string().contains("(5)"));
        assert_eq!(v.in_range("x", 0.5, 0.0, 1.0).unwrap(), 0.5);
    }
}
