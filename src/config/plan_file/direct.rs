//! The two big sections of the plan file, `trajectory` and `wrench` (about 44 000 of its
//! 50 000 numbers), rendered straight from their arrays: no `serde_json::Value` per
//! number, and each form written once where it is used — the readable form straight into
//! the file's text, the canonical form into one buffer per section for the hashes — with
//! no pieces joined or copied. On this VM a fresh page costs ~6 µs to fault in, so the
//! copies cost more than the formatting.
//!
//! The bytes are exactly those the general path ([`super::render`]) writes for the same
//! values: the same serde_json number formatting, keys sorted, a list of scalars on one
//! line and a list of rows one row a line; a unit test compares the two.
//!
//! Only the common shape is handled: every array has more than [`MAX_FLAT_LIST`] entries
//! (so the readable layout puts one row a line) and every number is finite. Anything else
//! (a tiny N_traj, a NaN to be named by key path) is left to the general path:
//! [`BigSections::of`] returns `None`.

use super::{TrajectoryRecord, WrenchRecord};

/// The longest list of rows the readable layout still writes on one line (`render::flat`).
const MAX_FLAT_LIST: usize = 8;

/// One child array of a big section.
enum Column<'a> {
    /// One number per sample (written on one line).
    Scalars(&'a [f64]),
    /// Six numbers per sample (one row a line).
    Rows6(&'a [[f64; 6]]),
    /// Three numbers per sample (one row a line).
    Rows3(&'a [[f64; 3]]),
}

impl Column<'_> {
    fn len(&self) -> usize {
        match self {
            Column::Scalars(v) => v.len(),
            Column::Rows6(v) => v.len(),
            Column::Rows3(v) => v.len(),
        }
    }

    fn all_finite(&self) -> bool {
        match self {
            Column::Scalars(v) => v.iter().all(|x| x.is_finite()),
            Column::Rows6(v) => v.iter().flatten().all(|x| x.is_finite()),
            Column::Rows3(v) => v.iter().flatten().all(|x| x.is_finite()),
        }
    }

    /// How many numbers it holds.
    fn numbers(&self) -> usize {
        match self {
            Column::Scalars(v) => v.len(),
            Column::Rows6(v) => 6 * v.len(),
            Column::Rows3(v) => 3 * v.len(),
        }
    }

    /// Canonical form: `[a,b]` or `[[a,b],[c,d]]`.
    fn canonical_into(&self, out: &mut Vec<u8>) {
        let mut keep = |_: &mut Vec<u8>| {};
        match self {
            Column::Scalars(v) => row(v, b",", out),
            Column::Rows6(v) => rows(v, b"[", b",", b"]", b",", out, &mut keep),
            Column::Rows3(v) => rows(v, b"[", b",", b"]", b",", out, &mut keep),
        }
    }

    /// Readable form as a child of a top-level section (indent 2): scalars on one line,
    /// rows one a line at indent 3.
    fn pretty_into(&self, out: &mut Vec<u8>, spill: &mut impl FnMut(&mut Vec<u8>)) {
        const OPEN: &[u8] = b"[\n      ";
        const CLOSE: &[u8] = b"\n    ]";
        const NEXT: &[u8] = b",\n      ";
        match self {
            Column::Scalars(v) => row(v, b", ", out),
            Column::Rows6(v) => rows(v, OPEN, b", ", CLOSE, NEXT, out, spill),
            Column::Rows3(v) => rows(v, OPEN, b", ", CLOSE, NEXT, out, spill),
        }
        spill(out);
    }
}

/// A finite number exactly as serde_json prints it (its shortest round-trip form).
#[inline]
fn number(x: f64, out: &mut Vec<u8>) {
    // Writing a number into a Vec cannot fail.
    let _ = serde_json::to_writer(&mut *out, &x);
}

/// `[a<sep>b<sep>…]`.
fn row(v: &[f64], sep: &[u8], out: &mut Vec<u8>) {
    out.push(b'[');
    for (i, &x) in v.iter().enumerate() {
        if i > 0 {
            out.extend_from_slice(sep);
        }
        number(x, out);
    }
    out.push(b']');
}

/// A non-empty list of rows: `open`, the rows separated by `next`, `close`; `spill(out)`
/// after each row (see [`BigSections::pretty_entries_into`]).
fn rows<const N: usize>(
    v: &[[f64; N]],
    open: &[u8],
    sep: &[u8],
    close: &[u8],
    next: &[u8],
    out: &mut Vec<u8>,
    spill: &mut impl FnMut(&mut Vec<u8>),
) {
    out.extend_from_slice(open);
    for (i, r) in v.iter().enumerate() {
        if i > 0 {
            out.extend_from_slice(next);
        }
        row(r, sep, out);
        spill(out);
    }
    out.extend_from_slice(close);
}

/// A section: its key and its children, sorted by key as the canonical form has them.
type Section<'a> = (&'static str, Vec<(&'static str, Column<'a>)>);

/// The `trajectory` and `wrench` sections of a plan file, ready to render.
pub(super) struct BigSections<'a> {
    sections: [Section<'a>; 2],
}

impl<'a> BigSections<'a> {
    /// The sections of `t` and `w`, sorted by key; `None` when they are not of the common
    /// shape (see the module doc).
    pub(super) fn of(t: &'a TrajectoryRecord, w: &'a WrenchRecord) -> Option<Self> {
        let traj = vec![
            ("jerk_rad_s3", Column::Rows6(&t.jerk_rad_s3)),
            ("power_w", Column::Scalars(&t.power_w)),
            ("q_rad", Column::Rows6(&t.q_rad)),
            ("qd_rad_s", Column::Rows6(&t.qd_rad_s)),
            ("qdd_rad_s2", Column::Rows6(&t.qdd_rad_s2)),
            ("t_s", Column::Scalars(&t.t_s)),
            ("tau_nm", Column::Rows6(&t.tau_nm)),
        ];
        let wrench = vec![
            ("given_force_n", Column::Rows3(&w.given_force_n)),
            ("given_torque_nm", Column::Rows3(&w.given_torque_nm)),
            ("planned_force_n", Column::Rows3(&w.planned_force_n)),
            ("planned_torque_nm", Column::Rows3(&w.planned_torque_nm)),
        ];
        let ok = traj.iter().chain(&wrench).all(|(_, c)| c.len() > MAX_FLAT_LIST && c.all_finite());
        ok.then_some(Self { sections: [("trajectory", traj), ("wrench", wrench)] })
    }

    /// The section keys, in order.
    pub(super) fn keys(&self) -> [&'static str; 2] {
        [self.sections[0].0, self.sections[1].0]
    }

    /// Each section's canonical JSON (`{"key":[…],…}`), in order.
    pub(super) fn canonical(&self) -> [Vec<u8>; 2] {
        self.sections.each_ref().map(|(_, children)| {
            let size = children.iter().map(|(_, c)| 26 * c.numbers() + 32).sum();
            let mut out = Vec::with_capacity(size);
            out.push(b'{');
            for (i, (k, c)) in children.iter().enumerate() {
                if i > 0 {
                    out.push(b',');
                }
                key_into(k, &mut out);
                out.push(b':');
                c.canonical_into(&mut out);
            }
            out.push(b'}');
            out
        })
    }

    /// Both sections as entries of the file's readable layout, `  "trajectory": {…},\n
    /// "wrench": {…}` (no separator before or after), appended to `out`; `spill(out)` is
    /// called after every row, so a caller writing a file can drain `out` into it as it
    /// fills instead of holding the whole text (`|_| {}` keeps everything in `out`).
    pub(super) fn pretty_entries_into(&self, out: &mut Vec<u8>, mut spill: impl FnMut(&mut Vec<u8>)) {
        for (s, (key, children)) in self.sections.iter().enumerate() {
            if s > 0 {
                out.extend_from_slice(b",\n");
            }
            out.extend_from_slice(b"  ");
            key_into(key, out);
            out.extend_from_slice(b": {\n");
            for (i, (k, c)) in children.iter().enumerate() {
                out.extend_from_slice(b"    ");
                key_into(k, out);
                out.extend_from_slice(b": ");
                c.pretty_into(out, &mut spill);
                out.extend_from_slice(if i + 1 < children.len() { b",\n" } else { b"\n" });
            }
            out.extend_from_slice(b"  }");
        }
    }
}

/// A JSON object key as serde_json escapes it (these keys need no escaping).
fn key_into(k: &str, out: &mut Vec<u8>) {
    out.push(b'"');
    out.extend_from_slice(k.as_bytes());
    out.push(b'"');
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::plan_file::render::{canonical, render_bytes};

    fn records(n: usize) -> (TrajectoryRecord, WrenchRecord) {
        // Numbers serde_json prints in different forms: integers, -0, tiny, huge.
        let x = |k: usize, i: usize| match (k * 7 + i) % 5 {
            0 => (k * 6 + i) as f64,
            1 => -0.0,
            2 => 1e-300 * (k + 1) as f64,
            3 => -6.02214076e23 / (i + 1) as f64,
            _ => (k as f64 + 0.1) / 3.0,
        };
        let r6 = |o: usize| (0..n).map(|k| std::array::from_fn(|i| x(k + o, i))).collect::<Vec<[f64; 6]>>();
        let r3 = |o: usize| (0..n).map(|k| std::array::from_fn(|i| x(k + o, i))).collect::<Vec<[f64; 3]>>();
        let t = TrajectoryRecord {
            t_s: (0..n).map(|k| k as f64 * 0.06).collect(),
            q_rad: r6(1),
            qd_rad_s: r6(2),
            qdd_rad_s2: r6(3),
            jerk_rad_s3: r6(4),
            tau_nm: r6(5),
            power_w: (0..n).map(|k| x(k, 3)).collect(),
        };
        let w = WrenchRecord {
            planned_force_n: r3(6),
            planned_torque_nm: r3(7),
            given_force_n: r3(8),
            given_torque_nm: r3(9),
        };
        (t, w)
    }

    #[test]
    fn the_big_sections_render_as_the_general_path_does() {
        for n in [9, 10, 57] {
            let (t, w) = records(n);
            let big = BigSections::of(&t, &w).expect("common shape");
            let v = serde_json::json!({ "trajectory": t, "wrench": w });
            let c = big.canonical();
            assert_eq!(c[0], canonical(&v["trajectory"]), "{n}");
            assert_eq!(c[1], canonical(&v["wrench"]), "{n}");
            let mut text = b"{\n".to_vec();
            big.pretty_entries_into(&mut text, |_| {});
            text.extend_from_slice(b"\n}\n");
            assert_eq!(String::from_utf8(text).unwrap(), String::from_utf8(render_bytes(&v)).unwrap(), "{n}");
        }
    }

    #[test]
    fn short_or_non_finite_arrays_are_left_to_the_general_path() {
        let (t, w) = records(MAX_FLAT_LIST);
        assert!(BigSections::of(&t, &w).is_none());
        let (mut t, w) = records(20);
        t.qdd_rad_s2[3][2] = f64::NAN;
        assert!(BigSections::of(&t, &w).is_none());
        let (t, mut w) = records(20);
        w.given_force_n[19][0] = f64::INFINITY;
        assert!(BigSections::of(&t, &w).is_none());
    }
}
