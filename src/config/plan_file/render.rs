//! The plan file's two JSON forms: the canonical form the section hashes and the checksum
//! cover (keys sorted at every level, no whitespace, numbers in serde_json's shortest
//! round-trip form) and the readable form that is written (one line per sample, top-level
//! keys in reading order).
//!
//! Both come from one walk over the value ([`both`]): every key and number is formatted
//! once, into the canonical buffer, and copied into the readable one, and a null (a NaN
//! or infinity) is noticed on the way. The top-level sections, and the values of the big
//! ones (the trajectory and wrench arrays), are rendered on the planner's threads
//! ([`crate::plan::par::map_dynamic`]); the bytes do not depend on the thread count.

use serde_json::{Map, Value};

/// Top-level keys in the order a reader expects them (others follow, sorted). The two big
/// sections, `trajectory` and `wrench`, come after every other section but the seal
/// records, which `super::seal` relies on.
const TOP_ORDER: [&str; 23] = [
    "format",
    "scenario",
    "robot",
    "t_p_s",
    "n_dis",
    "n_traj",
    "tolerances",
    "energy_j",
    "errors",
    "violations",
    "comparison",
    "singular",
    "path",
    "chosen",
    "alternatives",
    "baselines",
    "branch_table",
    "n_dis_sweep",
    "trajectory",
    "wrench",
    "section_sha256",
    "checksum",
    "",
];

/// A scalar exactly as serde_json prints it (shortest round-trip form for floats), written
/// straight into `out` (no intermediate string).
#[inline]
fn scalar_into(v: &Value, out: &mut Vec<u8>) {
    // Writing a scalar into a Vec cannot fail.
    let _ = serde_json::to_writer(&mut *out, v);
}

/// A JSON string (an object key) as serde_json escapes it.
#[inline]
fn key_into(k: &str, out: &mut Vec<u8>) {
    let _ = serde_json::to_writer(&mut *out, k);
}

/// An object's keys in canonical (byte-wise sorted) order, whatever order the map keeps.
fn sorted_keys(m: &Map<String, Value>) -> Vec<&String> {
    let mut keys: Vec<&String> = m.keys().collect();
    keys.sort_unstable();
    keys
}

/// Canonical JSON of `v` appended to `out`.
pub(super) fn canonical_into(v: &Value, out: &mut Vec<u8>) {
    match v {
        Value::Object(m) => {
            out.push(b'{');
            for (i, k) in sorted_keys(m).into_iter().enumerate() {
                if i > 0 {
                    out.push(b',');
                }
                key_into(k, out);
                out.push(b':');
                canonical_into(&m[k.as_str()], out);
            }
            out.push(b'}');
        }
        Value::Array(a) => {
            out.push(b'[');
            for (i, x) in a.iter().enumerate() {
                if i > 0 {
                    out.push(b',');
                }
                canonical_into(x, out);
            }
            out.push(b']');
        }
        other => scalar_into(other, out),
    }
}

/// Canonical JSON of `v`.
pub(super) fn canonical(v: &Value) -> Vec<u8> {
    let mut s = Vec::new();
    canonical_into(v, &mut s);
    s
}

/// A value is written on one line when it is a scalar, an array of scalars, or a small
/// object or array of those.
fn flat(v: &Value) -> bool {
    let scalar = |x: &Value| !matches!(x, Value::Array(_) | Value::Object(_));
    match v {
        Value::Array(a) => {
            a.iter().all(scalar) || (a.len() <= 8 && a.iter().all(|x| flat(x) && !x.is_object()))
        }
        Value::Object(m) => m.len() <= 8 && m.values().all(|x| scalar(x) || (x.is_array() && flat(x))),
        _ => true,
    }
}

fn pad(out: &mut Vec<u8>, indent: usize) {
    out.resize(out.len() + 2 * indent, b' ');
}

/// The two forms of one value; `null` says whether it holds a null anywhere.
#[derive(Debug, Default)]
pub(super) struct Rendered {
    /// Canonical JSON.
    pub canonical: Vec<u8>,
    /// The readable layout, as it appears at its indent in the file.
    pub pretty: Vec<u8>,
    /// Whether a null (a non-finite number) was written.
    pub null: bool,
}

/// Writes `v` in canonical form to `c` and in readable form (at `indent`) to `p`; returns
/// whether it holds a null. `p` receives exactly what the readable layout of the file has
/// for `v`: a flat value inline (`", "` and `": "` separators), anything else one entry a
/// line.
fn both(v: &Value, indent: usize, c: &mut Vec<u8>, p: &mut Vec<u8>) -> bool {
    if flat(v) {
        return inline_both(v, c, p);
    }
    let mut null = false;
    match v {
        Value::Object(m) => {
            let keys = sorted_keys(m);
            c.push(b'{');
            p.extend_from_slice(b"{\n");
            for (i, k) in keys.iter().enumerate() {
                if i > 0 {
                    c.push(b',');
                }
                pad(p, indent + 1);
                key_both(k, c, p);
                null |= both(&m[k.as_str()], indent + 1, c, p);
                p.extend_from_slice(if i + 1 < keys.len() { b",\n" } else { b"\n" });
            }
            c.push(b'}');
            pad(p, indent);
            p.push(b'}');
        }
        Value::Array(a) => {
            c.push(b'[');
            p.extend_from_slice(b"[\n");
            for (i, x) in a.iter().enumerate() {
                if i > 0 {
                    c.push(b',');
                }
                pad(p, indent + 1);
                null |= both(x, indent + 1, c, p);
                p.extend_from_slice(if i + 1 < a.len() { b",\n" } else { b"\n" });
            }
            c.push(b']');
            pad(p, indent);
            p.push(b']');
        }
        other => null = scalar_both(other, c, p),
    }
    null
}

/// `"key":` to `c` and `"key": ` to `p`, the key escaped once.
#[inline]
fn key_both(k: &str, c: &mut Vec<u8>, p: &mut Vec<u8>) {
    let start = c.len();
    key_into(k, c);
    p.extend_from_slice(&c[start..]);
    c.push(b':');
    p.extend_from_slice(b": ");
}

/// A scalar formatted once into `c` and copied to `p`; whether it is null.
#[inline]
fn scalar_both(v: &Value, c: &mut Vec<u8>, p: &mut Vec<u8>) -> bool {
    let start = c.len();
    scalar_into(v, c);
    p.extend_from_slice(&c[start..]);
    v.is_null()
}

/// A flat value on one line in `p`, canonical in `c`.
fn inline_both(v: &Value, c: &mut Vec<u8>, p: &mut Vec<u8>) -> bool {
    let mut null = false;
    match v {
        Value::Object(m) => {
            c.push(b'{');
            p.push(b'{');
            for (i, k) in sorted_keys(m).into_iter().enumerate() {
                if i > 0 {
                    c.push(b',');
                    p.extend_from_slice(b", ");
                }
                key_both(k, c, p);
                null |= inline_both(&m[k.as_str()], c, p);
            }
            c.push(b'}');
            p.push(b'}');
        }
        Value::Array(a) => {
            c.push(b'[');
            p.push(b'[');
            for (i, x) in a.iter().enumerate() {
                if i > 0 {
                    c.push(b',');
                    p.extend_from_slice(b", ");
                }
                null |= inline_both(x, c, p);
            }
            c.push(b']');
            p.push(b']');
        }
        other => null = scalar_both(other, c, p),
    }
    null
}

/// `v` rendered both ways as a top-level section (readable form at indent 1).
pub(super) fn section(v: &Value) -> Rendered {
    let mut r = Rendered::default();
    r.null = both(v, 1, &mut r.canonical, &mut r.pretty);
    r
}

/// A rough size of `v` in scalars, from the first element of each array: enough to hand
/// the biggest pieces out first.
fn weight(v: &Value) -> usize {
    match v {
        Value::Array(a) => a.len() * a.first().map_or(1, weight),
        Value::Object(m) => 1 + m.values().map(weight).sum::<usize>(),
        Value::String(s) => 1 + s.len() / 16,
        _ => 1,
    }
}

/// Every value of `m` but the keys in `skip`, rendered as a top-level section, by key
/// (sorted). A section that is a non-flat object is rendered per value, so the big arrays
/// inside the trajectory and the wrench spread over the threads too; the pieces are
/// joined exactly as [`both`] would have written the whole.
pub(super) fn sections<'a>(
    m: &'a Map<String, Value>,
    skip: &[&str],
    threads: usize,
) -> Vec<(&'a str, Rendered)> {
    let keys: Vec<&'a String> = sorted_keys(m).into_iter().filter(|k| !skip.contains(&k.as_str())).collect();
    let split: Vec<Option<Vec<&'a String>>> = keys
        .iter()
        .map(|k| match &m[k.as_str()] {
            Value::Object(o) if !flat(&m[k.as_str()]) => Some(sorted_keys(o)),
            _ => None,
        })
        .collect();
    // Work items: (section, child key), the biggest first.
    let mut items: Vec<(usize, Option<&'a String>, &'a Value)> = Vec::new();
    for (s, k) in keys.iter().enumerate() {
        let v = &m[k.as_str()];
        match (&split[s], v) {
            (Some(children), Value::Object(o)) => {
                items.extend(children.iter().map(|c| (s, Some(*c), &o[c.as_str()])));
            }
            _ => items.push((s, None, v)),
        }
    }
    items.sort_by_key(|&(.., v)| std::cmp::Reverse(weight(v)));
    let rendered = crate::plan::par::map_dynamic(items.len(), threads, |i| {
        let (_, child, v) = items[i];
        let mut r = Rendered::default();
        // A child of a split section sits one level deeper than a section.
        let indent = if child.is_some() { 2 } else { 1 };
        r.null = both(v, indent, &mut r.canonical, &mut r.pretty);
        r
    });
    let mut whole: Vec<Option<Rendered>> = (0..keys.len()).map(|_| None).collect();
    let mut pieces: Vec<Vec<(&str, Rendered)>> = (0..keys.len()).map(|_| Vec::new()).collect();
    for ((s, child, _), r) in items.into_iter().zip(rendered) {
        match child {
            Some(c) => pieces[s].push((c.as_str(), r)),
            None => whole[s] = Some(r),
        }
    }
    keys.iter()
        .zip(whole)
        .zip(pieces)
        .map(|((k, w), mut parts)| {
            let r = w.unwrap_or_else(|| {
                parts.sort_unstable_by(|a, b| a.0.cmp(b.0));
                join_object(&parts, 1)
            });
            (k.as_str(), r)
        })
        .collect()
}

/// The object of the rendered `parts` (sorted by key), as [`both`] writes a non-flat
/// object at `indent`.
pub(super) fn join_object(parts: &[(&str, Rendered)], indent: usize) -> Rendered {
    let size = parts.iter().map(|(k, r)| k.len() + r.pretty.len() + 8 + 2 * indent).sum();
    let mut out =
        Rendered { canonical: Vec::with_capacity(size), pretty: Vec::with_capacity(size), null: false };
    let (c, p) = (&mut out.canonical, &mut out.pretty);
    c.push(b'{');
    p.extend_from_slice(b"{\n");
    for (i, (k, r)) in parts.iter().enumerate() {
        if i > 0 {
            c.push(b',');
        }
        pad(p, indent + 1);
        key_both(k, c, p);
        c.extend_from_slice(&r.canonical);
        p.extend_from_slice(&r.pretty);
        p.extend_from_slice(if i + 1 < parts.len() { b",\n" } else { b"\n" });
        out.null |= r.null;
    }
    c.push(b'}');
    pad(p, indent);
    p.push(b'}');
    out
}

/// Where top-level key `k` comes in the reading order.
fn rank(k: &str) -> usize {
    TOP_ORDER.iter().position(|t| *t == k).unwrap_or(TOP_ORDER.len() - 1)
}

/// Whether top-level key `a` is written before `b`.
pub(super) fn reads_before(a: &str, b: &str) -> bool {
    (rank(a), a) < (rank(b), b)
}

/// One top-level entry of the file's text, `  "key": <pretty>` (no separator).
pub(super) fn entry_into(out: &mut Vec<u8>, key: &str, pretty: &[u8]) {
    pad(out, 1);
    key_into(key, out);
    out.extend_from_slice(b": ");
    out.extend_from_slice(pretty);
}

/// The opening of the file's text and the entries of `parts` (top-level sections'
/// readable forms, any order) in reading order, separated, without the closing.
pub(super) fn entries_into(out: &mut Vec<u8>, parts: &[(&str, &[u8])]) {
    let mut order: Vec<usize> = (0..parts.len()).collect();
    order.sort_by(|&a, &b| rank(parts[a].0).cmp(&rank(parts[b].0)).then(parts[a].0.cmp(parts[b].0)));
    out.extend_from_slice(b"{\n");
    for (i, &j) in order.iter().enumerate() {
        if i > 0 {
            out.extend_from_slice(b",\n");
        }
        entry_into(out, parts[j].0, parts[j].1);
    }
}

/// The file's text from its top-level sections' readable forms (any order): keys in
/// reading order, as the readable layout of the whole object.
pub(super) fn file_text(parts: &[(&str, &[u8])]) -> Vec<u8> {
    let size = parts.iter().map(|(k, p)| k.len() + p.len() + 8).sum::<usize>() + 4;
    let mut out = Vec::with_capacity(size);
    entries_into(&mut out, parts);
    out.extend_from_slice(if parts.is_empty() { b"}\n" } else { b"\n}\n" });
    out
}

/// `value` as indented JSON bytes with one line per sample; top-level keys in reading
/// order (an object; anything else on its own, as a section would be written).
pub(super) fn render_bytes(value: &Value) -> Vec<u8> {
    match value {
        Value::Object(m) => {
            let parts = sections(m, &[], crate::plan::par::default_threads());
            let texts: Vec<(&str, &[u8])> = parts.iter().map(|(k, r)| (*k, r.pretty.as_slice())).collect();
            file_text(&texts)
        }
        other => {
            let mut r = Rendered::default();
            both(other, 0, &mut r.canonical, &mut r.pretty);
            r.pretty.push(b'\n');
            r.pretty
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The readable layout as it was written before the one-walk renderer: the reference
    /// the new bytes must equal.
    fn reference(v: &Value, indent: usize, top: bool, out: &mut Vec<u8>) {
        fn inline(v: &Value, out: &mut Vec<u8>) {
            match v {
                Value::Object(m) => {
                    out.push(b'{');
                    for (i, k) in sorted_keys(m).into_iter().enumerate() {
                        if i > 0 {
                            out.extend_from_slice(b", ");
                        }
                        key_into(k, out);
                        out.extend_from_slice(b": ");
                        inline(&m[k.as_str()], out);
                    }
                    out.push(b'}');
                }
                Value::Array(a) => {
                    out.push(b'[');
                    for (i, x) in a.iter().enumerate() {
                        if i > 0 {
                            out.extend_from_slice(b", ");
                        }
                        inline(x, out);
                    }
                    out.push(b']');
                }
                other => scalar_into(other, out),
            }
        }
        if flat(v) && !(top && v.is_object()) {
            return inline(v, out);
        }
        match v {
            Value::Object(m) => {
                let mut keys = sorted_keys(m);
                if top {
                    let rank =
                        |k: &str| TOP_ORDER.iter().position(|t| *t == k).unwrap_or(TOP_ORDER.len() - 1);
                    keys.sort_by(|a, b| rank(a).cmp(&rank(b)).then(a.cmp(b)));
                }
                out.extend_from_slice(b"{\n");
                for (i, k) in keys.iter().enumerate() {
                    pad(out, indent + 1);
                    key_into(k, out);
                    out.extend_from_slice(b": ");
                    reference(&m[k.as_str()], indent + 1, false, out);
                    out.extend_from_slice(if i + 1 < keys.len() { b",\n" } else { b"\n" });
                }
                pad(out, indent);
                out.push(b'}');
            }
            Value::Array(a) => {
                out.extend_from_slice(b"[\n");
                for (i, x) in a.iter().enumerate() {
                    pad(out, indent + 1);
                    reference(x, indent + 1, false, out);
                    out.extend_from_slice(if i + 1 < a.len() { b",\n" } else { b"\n" });
                }
                pad(out, indent);
                out.push(b']');
            }
            other => scalar_into(other, out),
        }
    }

    fn sample() -> Value {
        let rows: Vec<[f64; 6]> =
            (0..40).map(|k| std::array::from_fn(|i| (k * 6 + i) as f64 / 7.0)).collect();
        serde_json::json!({
            "trajectory": { "t_s": (0..40).map(|k| k as f64 * 0.1).collect::<Vec<_>>(), "q_rad": rows,
                            "nested": { "deep": [[1, 2], [3, 4]], "x": 1 } },
            "alternatives": [{ "nodes": [0, 1, 2], "energy_j": 1.5, "branches": ["a\"b", "c\\d"] }],
            "small": { "a": 1, "b": [1.0, 2.5] },
            "empty_obj": {},
            "empty_arr": [],
            "format": "orbitrig-plan/2",
            "checksum": "sha256:00",
            "zz": [{ "k": 1 }, { "k": 2 }],
            "n": 3
        })
    }

    #[test]
    fn one_walk_renders_the_reference_layout_and_canonical_form() {
        let v = sample();
        let mut want = Vec::new();
        reference(&v, 0, true, &mut want);
        want.push(b'\n');
        assert_eq!(String::from_utf8(render_bytes(&v)).unwrap(), String::from_utf8(want).unwrap());
        let Value::Object(m) = &v else { unreachable!() };
        for (k, r) in sections(m, &["checksum"], 2) {
            assert_eq!(r.canonical, canonical(&m[k]), "{k}");
            assert!(!r.null);
        }
        // A scalar or array on its own.
        let a = serde_json::json!([[1, 2], [3, 4], [5, 6], [7, 8], [9, 10], [1, 1], [2, 2], [3, 3], [4, 4]]);
        let mut want = Vec::new();
        reference(&a, 0, true, &mut want);
        want.push(b'\n');
        assert_eq!(render_bytes(&a), want);
    }

    #[test]
    fn a_null_is_noticed_in_any_piece() {
        let mut v = sample();
        v["trajectory"]["q_rad"][3][2] = Value::Null;
        let Value::Object(m) = &v else { unreachable!() };
        let nulls: Vec<&str> =
            sections(m, &[], 2).into_iter().filter(|(_, r)| r.null).map(|(k, _)| k).collect();
        assert_eq!(nulls, ["trajectory"]);
    }
}
