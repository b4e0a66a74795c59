//! The two big sections of the plan file, `trajectory` and `wrench` (about 44 000 of its
//! 50 000 numbers), rendered in both forms straight from their arrays: no
//! `serde_json::Value` per number, no tree to build and free. The bytes are exactly those
//! [`super::render::sections`] writes for the same values (the same serde_json number
//! formatting, the same keys sorted, the same layout: a list of scalars on one line, a
//! list of rows one row a line), so the section hashes, the checksum and the file are
//! unchanged; a unit test compares the two renderings.
//!
//! Only the common shape is handled here: every array has more than [`MAX_FLAT_LIST`]
//! entries (so the readable layout puts one row a line) and every number is finite.
//! Anything else (a tiny N_traj, a NaN to be named by key path) is left to the general
//! path, which [`direct_sections`] says by returning `None`.

use super::render::{Rendered, join_object};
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

    /// Rough size in numbers, to hand the biggest out first.
    fn weight(&self) -> usize {
        match self {
            Column::Scalars(v) => v.len(),
            Column::Rows6(v) => 6 * v.len(),
            Column::Rows3(v) => 3 * v.len(),
        }
    }

    /// Both forms as a child of a top-level section (readable form at indent 2).
    fn render(&self) -> Rendered {
        // About 20 bytes a number in either form.
        let size = 24 * self.weight() + 16;
        let mut r =
            Rendered { canonical: Vec::with_capacity(size), pretty: Vec::with_capacity(size), null: false };
        match self {
            Column::Scalars(v) => inline_row(v, &mut r.canonical, &mut r.pretty),
            Column::Rows6(v) => rows(v, &mut r.canonical, &mut r.pretty),
            Column::Rows3(v) => rows(v, &mut r.canonical, &mut r.pretty),
        }
        r
    }
}

/// A finite number exactly as serde_json prints it (its shortest round-trip form), into
/// `c` and copied to `p`.
#[inline]
fn number(x: f64, c: &mut Vec<u8>, p: &mut Vec<u8>) {
    let start = c.len();
    // Writing a number into a Vec cannot fail.
    let _ = serde_json::to_writer(&mut *c, &x);
    p.extend_from_slice(&c[start..]);
}

/// `[a,b,…]` to `c` and `[a, b, …]` to `p`.
fn inline_row(v: &[f64], c: &mut Vec<u8>, p: &mut Vec<u8>) {
    c.push(b'[');
    p.push(b'[');
    for (i, &x) in v.iter().enumerate() {
        if i > 0 {
            c.push(b',');
            p.extend_from_slice(b", ");
        }
        number(x, c, p);
    }
    c.push(b']');
    p.push(b']');
}

/// A list of rows at indent 2: canonical on one line, readable one row a line.
fn rows<const N: usize>(v: &[[f64; N]], c: &mut Vec<u8>, p: &mut Vec<u8>) {
    c.push(b'[');
    p.extend_from_slice(b"[\n");
    for (i, row) in v.iter().enumerate() {
        if i > 0 {
            c.push(b',');
        }
        p.extend_from_slice(b"      ");
        inline_row(row, c, p);
        p.extend_from_slice(if i + 1 < v.len() { b",\n" } else { b"\n" });
    }
    c.push(b']');
    p.extend_from_slice(b"    ]");
}

/// The `trajectory` and `wrench` sections, both forms, as `(key, rendered)` sorted by
/// key; `None` when they are not of the common shape (see the module doc).
pub(super) fn direct_sections(
    t: &TrajectoryRecord,
    w: &WrenchRecord,
) -> Option<[(&'static str, Rendered); 2]> {
    // Children sorted by key, as the canonical form has them.
    let traj: [(&str, Column); 7] = [
        ("jerk_rad_s3", Column::Rows6(&t.jerk_rad_s3)),
        ("power_w", Column::Scalars(&t.power_w)),
        ("q_rad", Column::Rows6(&t.q_rad)),
        ("qd_rad_s", Column::Rows6(&t.qd_rad_s)),
        ("qdd_rad_s2", Column::Rows6(&t.qdd_rad_s2)),
        ("t_s", Column::Scalars(&t.t_s)),
        ("tau_nm", Column::Rows6(&t.tau_nm)),
    ];
    let wrench: [(&str, Column); 4] = [
        ("given_force_n", Column::Rows3(&w.given_force_n)),
        ("given_torque_nm", Column::Rows3(&w.given_torque_nm)),
        ("planned_force_n", Column::Rows3(&w.planned_force_n)),
        ("planned_torque_nm", Column::Rows3(&w.planned_torque_nm)),
    ];
    let columns: Vec<&(&str, Column)> = traj.iter().chain(&wrench).collect();
    if columns.iter().any(|(_, c)| c.len() <= MAX_FLAT_LIST || !c.all_finite()) {
        return None;
    }
    let mut order: Vec<usize> = (0..columns.len()).collect();
    order.sort_by_key(|&i| std::cmp::Reverse(columns[i].1.weight()));
    let threads = crate::plan::par::default_threads();
    let done = crate::plan::par::map_dynamic(order.len(), threads, |k| columns[order[k]].1.render());
    let mut rendered: Vec<Option<Rendered>> = (0..columns.len()).map(|_| None).collect();
    for (k, r) in order.into_iter().zip(done) {
        rendered[k] = Some(r);
    }
    let mut it = columns.iter().zip(rendered).map(|((key, _), r)| (*key, r.unwrap_or_default()));
    let traj_parts: Vec<(&str, Rendered)> = it.by_ref().take(traj.len()).collect();
    let wrench_parts: Vec<(&str, Rendered)> = it.collect();
    Some([("trajectory", join_object(&traj_parts, 1)), ("wrench", join_object(&wrench_parts, 1))])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::plan_file::render::sections;

    fn records(n: usize) -> (TrajectoryRecord, WrenchRecord) {
        // Numbers of every kind serde_json prints differently: integers, -0, tiny, huge.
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
            let v = serde_json::json!({ "trajectory": t, "wrench": w });
            let serde_json::Value::Object(m) = &v else { unreachable!() };
            let general = sections(m, &[]);
            let direct = direct_sections(&t, &w).expect("common shape");
            for ((gk, g), (dk, d)) in general.iter().zip(&direct) {
                assert_eq!(gk, dk);
                assert_eq!(
                    String::from_utf8_lossy(&d.canonical),
                    String::from_utf8_lossy(&g.canonical),
                    "{n} {gk}"
                );
                assert_eq!(
                    String::from_utf8_lossy(&d.pretty),
                    String::from_utf8_lossy(&g.pretty),
                    "{n} {gk}"
                );
                assert!(!d.null && !g.null);
            }
        }
    }

    #[test]
    fn short_or_non_finite_arrays_are_left_to_the_general_path() {
        let (t, w) = records(MAX_FLAT_LIST);
        assert!(direct_sections(&t, &w).is_none());
        let (mut t, w) = records(20);
        t.qdd_rad_s2[3][2] = f64::NAN;
        assert!(direct_sections(&t, &w).is_none());
        let (t, mut w) = records(20);
        w.given_force_n[19][0] = f64::INFINITY;
        assert!(direct_sections(&t, &w).is_none());
    }
}
