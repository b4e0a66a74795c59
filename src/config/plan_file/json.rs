//! The plan file's JSON: canonical form and checksum, a readable layout (one line per
//! sample), atomic writing, and reading back with validation that names the key.

use std::collections::BTreeMap;
use std::path::Path;

use serde_json::{Map, Value};
use sha2::{Digest, Sha256};

use super::build::{hex, sha256_hex};
use super::render::{self, canonical};
use super::{PLAN_FORMAT, PLAN_FORMAT_V1, PlanFile};
use crate::config::error::{ConfigError, read_file};

/// A plan value that is not a finite number: such a file could not be read back.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("plan value {key} is not a finite number")]
pub struct NotFinite {
    /// Dotted key path of the value.
    pub key: String,
}

/// Keys not covered by the section hashes.
pub(super) const UNHASHED: [&str; 2] = ["checksum", "section_sha256"];

/// sha256 of the canonical JSON of an object whose top-level values are already in
/// canonical form (`parts`, sorted by key, each value's text in consecutive pieces): the
/// same bytes as [`render::canonical_into`] of the object, hashed without joining them.
pub(super) fn object_sha256<'a, P: IntoIterator<Item = &'a [u8]>>(
    parts: impl IntoIterator<Item = (&'a str, P)>,
) -> String {
    let mut h = Sha256::new();
    h.update(b"{");
    let mut key = Vec::with_capacity(32);
    for (i, (k, bytes)) in parts.into_iter().enumerate() {
        key.clear();
        if i > 0 {
            key.push(b',');
        }
        let _ = serde_json::to_writer(&mut key, k);
        key.push(b':');
        h.update(&key);
        for piece in bytes {
            h.update(piece);
        }
    }
    h.update(b"}");
    hex(&h.finalize())
}

/// The canonical JSON of every top-level value but `checksum`, by key (sorted).
fn canonical_sections(m: &Map<String, Value>) -> BTreeMap<&str, Vec<u8>> {
    m.iter().filter(|(k, _)| k.as_str() != "checksum").map(|(k, v)| (k.as_str(), canonical(v))).collect()
}

/// `"sha256:<hex>"` of the canonical JSON of `value` without its `checksum` key.
pub fn checksum_of(value: &Value) -> String {
    match value {
        Value::Object(m) => {
            let parts = canonical_sections(m);
            format!("sha256:{}", object_sha256(parts.iter().map(|(k, b)| (*k, [b.as_slice()]))))
        }
        other => format!("sha256:{}", sha256_hex(&canonical(other))),
    }
}

/// sha256 of each hashed section's canonical JSON.
fn section_hashes(parts: &BTreeMap<&str, Vec<u8>>) -> BTreeMap<String, String> {
    parts
        .iter()
        .filter(|(k, _)| !UNHASHED.contains(k))
        .map(|(k, b)| ((*k).to_string(), sha256_hex(b)))
        .collect()
}

/// Whether `v` holds a null anywhere (a NaN or infinity serialises as null).
fn has_null(v: &Value) -> bool {
    match v {
        Value::Null => true,
        Value::Array(a) => a.iter().any(has_null),
        Value::Object(m) => m.values().any(has_null),
        _ => false,
    }
}

/// The first null in `v`, by key path.
pub(super) fn find_null(v: &Value, key: &str) -> Option<String> {
    if !has_null(v) {
        return None;
    }
    match v {
        Value::Null => Some(key.to_string()),
        Value::Array(a) => a.iter().enumerate().find_map(|(i, x)| find_null(x, &format!("{key}[{i}]"))),
        Value::Object(m) => m.iter().find_map(|(k, x)| {
            let sub = if key.is_empty() { k.clone() } else { format!("{key}.{k}") };
            find_null(x, &sub)
        }),
        _ => None,
    }
}

pub(super) fn to_value(file: &PlanFile) -> Value {
    // A struct of numbers, strings and vectors always serialises.
    serde_json::to_value(file).unwrap_or(Value::Null)
}

/// `value` as indented JSON with one line per sample; top-level keys in reading order.
pub fn render(value: &Value) -> String {
    // Only JSON text was written: always UTF-8.
    String::from_utf8(render::render_bytes(value)).unwrap_or_default()
}

/// The plan file's text.
pub fn to_json_text(file: &PlanFile) -> String {
    render(&to_value(file))
}

/// Writes `bytes` to `path` atomically: a temporary file in the same folder, flushed, then
/// renamed over `path`, so a reader never sees a half-written file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), ConfigError> {
    use std::io::Write;
    let mut f = AtomicFile::create(path)?;
    f.write_all(bytes).map_err(|e| f.error(&e))?;
    f.commit()
}

/// A file written under a temporary name beside `path` and renamed over it once it is
/// complete and on disk (`fsync`): a reader sees the old file or the whole new one, never
/// a part, and a crash leaves at most a stray `.NAME.tmp.PID`. Dropped uncommitted (an
/// error on the way), the temporary file is removed.
#[derive(Debug)]
pub struct AtomicFile {
    path: std::path::PathBuf,
    tmp: std::path::PathBuf,
    file: Option<std::fs::File>,
}

impl AtomicFile {
    /// Creates the temporary file for `path`.
    pub fn create(path: &Path) -> Result<Self, ConfigError> {
        let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
        let name = path.file_name().map_or_else(|| "plan".into(), |n| n.to_string_lossy().into_owned());
        let tmp = dir.join(format!(".{name}.tmp.{}", std::process::id()));
        let mut f = Self { path: path.to_path_buf(), tmp, file: None };
        f.file = Some(std::fs::File::create(&f.tmp).map_err(|e| f.error(&e))?);
        Ok(f)
    }

    /// The error of a failed write, naming the file.
    pub fn error(&self, e: &std::io::Error) -> ConfigError {
        ConfigError::new(&self.path, "-", format!("cannot write file: {e}"), "")
    }

    /// Puts what was written on disk and in place of the file.
    pub fn commit(mut self) -> Result<(), ConfigError> {
        let result = match self.file.take() {
            Some(f) => f.sync_all().and_then(|()| std::fs::rename(&self.tmp, &self.path)),
            None => Ok(()),
        };
        if result.is_err() {
            let _ = std::fs::remove_file(&self.tmp);
        }
        result.map_err(|e| self.error(&e))
    }
}

impl std::io::Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        match &mut self.file {
            Some(f) => f.write(buf),
            None => Err(std::io::Error::other("already committed")),
        }
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.file.as_mut().map_or(Ok(()), std::io::Write::flush)
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        // Still open: not committed, so not renamed.
        if self.file.take().is_some() {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// Writes a plan file atomically.
pub fn write_plan_file(path: &Path, file: &PlanFile) -> Result<(), ConfigError> {
    write_atomic(path, &render::render_bytes(&to_value(file)))
}

/// Reads and validates a plan file.
pub fn read_plan_file(path: &Path) -> Result<PlanFile, ConfigError> {
    parse_plan_file(path, &read_file(path)?)
}

/// Parses and validates plan file text; `file` names the source in errors. Checks, in this
/// order: JSON syntax (a cut-off file is named as such), the format string, that every
/// number is finite, the checksum (naming the section that changed), the schema, and the
/// consistency of lengths and times.
pub fn parse_plan_file(file: &Path, text: &str) -> Result<PlanFile, ConfigError> {
    let value: Value = serde_json::from_str(text).map_err(|e| {
        let mut err = ConfigError::json(file, &e);
        if e.is_eof() {
            err.problem = format!("the file ends early (truncated?): {}", err.problem);
        }
        err
    })?;
    let Value::Object(m) = &value else {
        return Err(ConfigError::new(file, "-", "a plan file is a JSON object", ""));
    };
    match m.get("format") {
        Some(Value::String(f)) if f == PLAN_FORMAT => {}
        Some(Value::String(f)) if f == PLAN_FORMAT_V1 => {
            return Err(ConfigError::new(
                file,
                "format",
                format!(
                    "an {PLAN_FORMAT_V1} file names its scenario and robot only by path, so it cannot be \
                     verified on its own; plan again (`orbitrig plan SCENARIO -o FILE`) for an \
                     {PLAN_FORMAT} file, which embeds them"
                ),
                f,
            ));
        }
        Some(other) => {
            return Err(ConfigError::new(file, "format", format!("must be \"{PLAN_FORMAT}\""), other));
        }
        None => return Err(ConfigError::new(file, "format", "missing: not an orbitrig plan file", "")),
    }
    if let Some(key) = find_null(&value, "") {
        return Err(ConfigError::new(file, key, "must be a finite number", "null"));
    }
    check_checksum(file, m)?;
    let plan: PlanFile = serde_path_to_error::deserialize(&value).map_err(|e| {
        let problem = e.inner().to_string();
        ConfigError::new(file, schema_key(&e.path().to_string(), &problem), problem, "")
    })?;
    validate(file, &plan)?;
    Ok(plan)
}

/// The key of a schema error: serde's path to the value, or for a missing or unknown
/// field the path of the table it belongs in with the field's name (serde names it only in
/// the message, and the path of a top-level field is `.`).
fn schema_key(path: &str, problem: &str) -> String {
    let field = ["missing field `", "unknown field `"]
        .iter()
        .find_map(|p| problem.strip_prefix(p))
        .and_then(|rest| rest.split('`').next());
    match (path, field) {
        ("." | "", Some(f)) => f.to_string(),
        ("." | "", None) => "-".to_string(),
        (p, Some(f)) if p.ends_with(f) => p.to_string(),
        (p, Some(f)) => format!("{p}.{f}"),
        (p, None) => p.to_string(),
    }
}

fn check_checksum(file: &Path, m: &Map<String, Value>) -> Result<(), ConfigError> {
    let recorded = match m.get("checksum") {
        Some(Value::String(s)) if s.starts_with("sha256:") => s.clone(),
        Some(other) => return Err(ConfigError::new(file, "checksum", "must be \"sha256:<hex>\"", other)),
        None => return Err(ConfigError::new(file, "checksum", "missing", "")),
    };
    let parts = canonical_sections(m);
    let actual = format!("sha256:{}", object_sha256(parts.iter().map(|(k, b)| (*k, [b.as_slice()]))));
    if actual == recorded {
        return Ok(());
    }
    let recorded_sections = m.get("section_sha256").and_then(Value::as_object);
    let changed: Vec<String> = section_hashes(&parts)
        .into_iter()
        .filter(|(k, h)| recorded_sections.and_then(|r| r.get(k)).and_then(Value::as_str) != Some(h.as_str()))
        .map(|(k, _)| k)
        .collect();
    let key = if changed.is_empty() { "checksum".to_string() } else { changed.join(", ") };
    Err(ConfigError::new(
        file,
        key,
        "content does not match the checksum: the file was changed after it was written",
        format!("recorded {recorded}, content {actual}"),
    ))
}

fn validate(file: &Path, p: &PlanFile) -> Result<(), ConfigError> {
    let err = |key: &str, problem: String, value: &dyn std::fmt::Display| {
        ConfigError::new(file, key, problem, value)
    };
    let positive = |key: &str, v: f64| if v > 0.0 { Ok(()) } else { Err(err(key, "must be > 0".into(), &v)) };
    positive("t_p_s", p.t_p_s)?;
    positive("tolerances.gamma_v_m_s", p.tolerances.gamma_v_m_s)?;
    positive("tolerances.gamma_omega_rad_s", p.tolerances.gamma_omega_rad_s)?;
    positive("tolerances.gamma_m_force_n", p.tolerances.gamma_m_force_n)?;
    positive("tolerances.gamma_m_torque_nm", p.tolerances.gamma_m_torque_nm)?;
    if p.n_traj < 2 {
        return Err(err("n_traj", "must be >= 2".into(), &p.n_traj));
    }
    if p.n_dis < 2 {
        return Err(err("n_dis", "must be >= 2".into(), &p.n_dis));
    }
    let t = &p.trajectory;
    let w = &p.wrench;
    let lengths = [
        ("trajectory.t_s", t.t_s.len()),
        ("trajectory.q_rad", t.q_rad.len()),
        ("trajectory.qd_rad_s", t.qd_rad_s.len()),
        ("trajectory.qdd_rad_s2", t.qdd_rad_s2.len()),
        ("trajectory.jerk_rad_s3", t.jerk_rad_s3.len()),
        ("trajectory.tau_nm", t.tau_nm.len()),
        ("trajectory.power_w", t.power_w.len()),
        ("wrench.planned_force_n", w.planned_force_n.len()),
        ("wrench.planned_torque_nm", w.planned_torque_nm.len()),
        ("wrench.given_force_n", w.given_force_n.len()),
        ("wrench.given_torque_nm", w.given_torque_nm.len()),
    ];
    for (key, n) in lengths {
        if n != p.n_traj {
            return Err(err(key, format!("has {n} samples but n_traj is {}", p.n_traj), &n));
        }
    }
    let n_nodes = p.path.nodes.len();
    if n_nodes != p.n_dis {
        return Err(err("path.nodes", format!("has {n_nodes} nodes but n_dis is {}", p.n_dis), &n_nodes));
    }
    for (i, a) in p.alternatives.iter().enumerate() {
        if a.nodes.len() != p.n_dis {
            let key = format!("alternatives[{i}].nodes");
            return Err(err(
                &key,
                format!("has {} nodes but n_dis is {}", a.nodes.len(), p.n_dis),
                &a.nodes.len(),
            ));
        }
    }
    if p.chosen >= p.alternatives.len() {
        return Err(err(
            "chosen",
            format!("must index alternatives ({} of them)", p.alternatives.len()),
            &p.chosen,
        ));
    }
    let times = |key: &str, ts: &mut dyn Iterator<Item = f64>| -> Result<(), ConfigError> {
        let mut prev = f64::NEG_INFINITY;
        for (k, t) in ts.enumerate() {
            if t < 0.0 || t > p.t_p_s * (1.0 + 1e-12) {
                return Err(err(&format!("{key}[{k}]"), format!("must be in [0, t_p_s = {}]", p.t_p_s), &t));
            }
            if t <= prev {
                let problem = format!("times must increase (the previous one is {prev})");
                return Err(err(&format!("{key}[{k}]"), problem, &t));
            }
            prev = t;
        }
        Ok(())
    };
    times("trajectory.t_s", &mut t.t_s.iter().copied())?;
    times("path.nodes.t_s", &mut p.path.nodes.iter().map(|n| n.t_s))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn canonical_form_sorts_keys_at_every_level() {
        let a: Value = serde_json::from_str(r#"{"b": 1, "a": {"d": [1.5, 2], "c": "x"}}"#).unwrap();
        assert_eq!(canonical(&a), br#"{"a":{"c":"x","d":[1.5,2]},"b":1}"#);
        // The checksum hashes the sections in place: the same as hashing the joined form.
        let mut no_checksum = a.clone();
        no_checksum["checksum"] = Value::from("x");
        assert_eq!(checksum_of(&no_checksum), format!("sha256:{}", sha256_hex(&canonical(&a))));
        let b: Value = serde_json::from_str(r#"{"a": {"c": "x", "d": [1.5, 2]}, "b": 1}"#).unwrap();
        assert_eq!(checksum_of(&a), checksum_of(&b));
    }

    #[test]
    fn floats_survive_render_and_parse_exactly() {
        let xs: [f64; 7] = [0.1, 1.0 / 3.0, 6.02214076e23, 5e-324, -2.2250738585072014e-308, 1e-7, 60.0];
        let v = serde_json::json!({ "x": xs });
        let back: Value = serde_json::from_str(&render(&v)).unwrap();
        let ys: Vec<f64> = back["x"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
        for (x, y) in xs.iter().zip(&ys) {
            assert_eq!(x.to_bits(), y.to_bits());
        }
        assert_eq!(checksum_of(&v), checksum_of(&back));
    }

    #[test]
    fn null_is_found_by_key_path() {
        let v: Value = serde_json::from_str(r#"{"a": {"b": [[1, 2], [3, null]]}}"#).unwrap();
        assert_eq!(find_null(&v, "").as_deref(), Some("a.b[1][1]"));
    }
}
