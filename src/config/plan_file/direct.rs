//! The two big sections of the plan file, `trajectory` and `wrench` (about 44 000 of its
//! 50 000 numbers), rendered straight from their arrays: no `serde_json::Value` per
//! number, and each number formatted once for both forms — the readable form straight
//! into the file's text, the canonical form in pieces for the hashes — with no pieces
//! joined or copied. On this VM a fresh page costs ~3.4 µs to fault in, so the copies
//! cost more than the formatting.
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

    /// Both forms of the column as a child of a top-level section (readable at indent 2:
    /// scalars on one line, rows one a line at indent 3).
    fn both_into(&self, w: &mut Dual<'_, impl FnMut(&mut Vec<u8>), impl FnMut(Vec<u8>)>) {
        const OPEN: &[u8] = b"[\n      ";
        const CLOSE: &[u8] = b"\n    ]";
        const NEXT: &[u8] = b",\n      ";
        match self {
            Column::Scalars(v) => w.row(v),
            Column::Rows6(v) => w.rows(v, OPEN, CLOSE, NEXT),
            Column::Rows3(v) => w.rows(v, OPEN, CLOSE, NEXT),
        }
    }
}

/// Bytes of canonical text per piece handed to the hasher.
const PIECE_BYTES: usize = 64 * 1024;

/// The two forms written side by side: the readable text into `pretty` (drained by
/// `spill` after every row), the canonical text into `canon`, handed to `emit(piece)` in
/// pieces of about [`PIECE_BYTES`].
struct Dual<'a, S, E> {
    pretty: &'a mut Vec<u8>,
    spill: S,
    canon: Vec<u8>,
    emit: E,
}

impl<S: FnMut(&mut Vec<u8>), E: FnMut(Vec<u8>)> Dual<'_, S, E> {
    /// The same bytes in both forms.
    fn both(&mut self, bytes: &[u8]) {
        self.pretty.extend_from_slice(bytes);
        self.canon.extend_from_slice(bytes);
    }

    /// A finite number exactly as serde_json prints it (its shortest round-trip form),
    /// formatted once.
    #[inline]
    fn number(&mut self, x: f64) {
        let start = self.canon.len();
        // Writing a number into a Vec cannot fail.
        let _ = serde_json::to_writer(&mut self.canon, &x);
        self.pretty.extend_from_slice(&self.canon[start..]);
    }

    /// `[a, b, …]` readable, `[a,b,…]` canonical.
    fn row(&mut self, v: &[f64]) {
        self.both(b"[");
        for (i, &x) in v.iter().enumerate() {
            if i > 0 {
                self.pretty.extend_from_slice(b", ");
                self.canon.push(b',');
            }
            self.number(x);
        }
        self.both(b"]");
    }

    /// A non-empty list of rows: readable `open`, the rows separated by `next`, `close`
    /// (canonical: `[`, `,`, `]`); the readable text is drained and a full canonical
    /// piece handed on after each row.
    fn rows<const N: usize>(&mut self, v: &[[f64; N]], open: &[u8], close: &[u8], next: &[u8]) {
        self.pretty.extend_from_slice(open);
        self.canon.push(b'[');
        for (i, r) in v.iter().enumerate() {
            if i > 0 {
                self.pretty.extend_from_slice(next);
                self.canon.push(b',');
            }
            self.row(r);
            (self.spill)(self.pretty);
            if self.canon.len() >= PIECE_BYTES {
                self.hand_on();
            }
        }
        self.pretty.extend_from_slice(close);
        self.canon.push(b']');
    }

    /// Hands the canonical text so far on as a piece.
    fn hand_on(&mut self) {
        let piece = std::mem::replace(&mut self.canon, Vec::with_capacity(PIECE_BYTES + 1024));
        (self.emit)(piece);
    }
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

    /// Bytes that hold the readable text of section `section` (a number takes at most 24
    /// bytes and its separator 2; the row breaks and keys fit in the rest).
    pub(super) fn readable_capacity(&self, section: usize) -> usize {
        self.sections[section].1.iter().map(|(_, c)| 26 * c.numbers() + 8 * c.len() + 64).sum()
    }

    /// Section `section` (0: `trajectory`, 1: `wrench`): as an entry of the file's
    /// readable layout, `  "trajectory": {…}` (no separator before or after), appended to
    /// `pretty`, with `spill(pretty)` after every row, so a caller writing a file can drain
    /// it as it fills instead of holding the whole text (`|_| {}` keeps everything); and its
    /// canonical JSON (`{"key":[…],…}`), handed to `emit(piece)` in consecutive pieces.
    /// Each number is formatted once for both.
    pub(super) fn render_section_into(
        &self,
        section: usize,
        pretty: &mut Vec<u8>,
        spill: impl FnMut(&mut Vec<u8>),
        emit: impl FnMut(Vec<u8>),
    ) {
        let (key, children) = &self.sections[section];
        let mut w = Dual { pretty, spill, canon: Vec::with_capacity(PIECE_BYTES + 1024), emit };
        w.pretty.extend_from_slice(b"  ");
        key_into(key, w.pretty);
        w.pretty.extend_from_slice(b": {\n");
        w.canon.push(b'{');
        for (i, (k, c)) in children.iter().enumerate() {
            if i > 0 {
                w.canon.push(b',');
            }
            w.pretty.extend_from_slice(b"    ");
            key_into(k, w.pretty);
            w.pretty.extend_from_slice(b": ");
            key_into(k, &mut w.canon);
            w.canon.push(b':');
            c.both_into(&mut w);
            (w.spill)(w.pretty);
            w.pretty.extend_from_slice(if i + 1 < children.len() { b",\n" } else { b"\n" });
        }
        w.pretty.extend_from_slice(b"  }");
        w.canon.push(b'}');
        w.hand_on();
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
        for n in [9, 10, 57, 3000] {
            let (t, w) = records(n);
            let big = BigSections::of(&t, &w).expect("common shape");
            let v = serde_json::json!({ "trajectory": t, "wrench": w });
            let mut text = b"{\n".to_vec();
            let mut pieces: [Vec<Vec<u8>>; 2] = Default::default();
            big.render_section_into(0, &mut text, |_| {}, |p| pieces[0].push(p));
            text.extend_from_slice(b",\n");
            big.render_section_into(1, &mut text, |_| {}, |p| pieces[1].push(p));
            text.extend_from_slice(b"\n}\n");
            assert_eq!(String::from_utf8(text).unwrap(), String::from_utf8(render_bytes(&v)).unwrap(), "{n}");
            // Long sections come in several pieces, none of them empty.
            assert_eq!(pieces[0].len() > 1, n == 3000, "{n}");
            assert!(pieces.iter().flatten().all(|p| !p.is_empty()));
            assert_eq!(pieces[0].concat(), canonical(&v["trajectory"]), "{n}");
            assert_eq!(pieces[1].concat(), canonical(&v["wrench"]), "{n}");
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
