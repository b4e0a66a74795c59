//! Sealing a plan file: the section hashes, the checksum over every key but itself, and the
//! file's readable text, from one rendering of each section.
//!
//! The common case (N_traj > 8, every number finite) renders the small sections through a
//! `serde_json::Value` tree, then the two big sections, `trajectory` and `wrench`,
//! straight from their arrays ([`BigSections`]), each number formatted once for both
//! forms; a second thread writes the text and hashes the canonical form in pieces as they
//! come.
//! Anything else takes the general path (the whole file as one tree, [`super::render`]).
//! Both give the same bytes.

use std::io::Write;

use serde_json::Value;

use sha2::{Digest, Sha256};

use super::build::{hex, sha256_hex};
use super::direct::BigSections;
use super::json::{NotFinite, UNHASHED, find_null, object_sha256, to_value};
use super::render::{self, Rendered};
use super::{PlanFile, TrajectoryRecord, WrenchRecord};

/// Fills in the section hashes and the checksum (the text is rendered and dropped).
pub(super) fn seal(file: PlanFile) -> Result<PlanFile, NotFinite> {
    seal_into(file, &mut std::io::sink()).map_err(SealError::in_memory)
}

/// Why a plan file was not sealed into a writer.
#[derive(Debug, thiserror::Error)]
pub enum SealError {
    /// A value is not a finite number (nothing was written).
    #[error(transparent)]
    NotFinite(#[from] NotFinite),
    /// The writer failed.
    #[error("cannot write the plan file: {0}")]
    Io(#[from] std::io::Error),
}

impl SealError {
    /// The error of sealing into memory (a `Vec` or a sink), which takes every write.
    pub(super) fn in_memory(self) -> NotFinite {
        match self {
            SealError::NotFinite(e) => e,
            SealError::Io(e) => unreachable!("memory takes every write: {e}"),
        }
    }
}

/// Fills in the section hashes and the checksum and writes the file's text (what
/// `write_plan_file` writes for it) to `out` as it is rendered, in pieces of about
/// [`SPILL_BYTES`], never the whole text in memory: on this VM every fresh page of a
/// 1 MB buffer costs a page fault of several µs. Nothing is written if a value is not
/// finite.
pub(super) fn seal_into(mut file: PlanFile, out: &mut (dyn Write + Send)) -> Result<PlanFile, SealError> {
    let trajectory = std::mem::take(&mut file.trajectory);
    let wrench = std::mem::take(&mut file.wrench);
    let sealed = match BigSections::of(&trajectory, &wrench) {
        Some(big) => seal_split(&mut file, &big, out),
        None => {
            (file.trajectory, file.wrench) = (trajectory, wrench);
            let (file, text) = seal_general(file)?;
            out.write_all(&text)?;
            return Ok(file);
        }
    };
    (file.trajectory, file.wrench) = (trajectory, wrench);
    sealed.map(|()| file)
}

/// Bytes of text held before they go to the writer.
const SPILL_BYTES: usize = 64 * 1024;

/// The whole file as one `Value` tree: every section rendered both ways, hashed, joined.
fn seal_general(mut file: PlanFile) -> Result<(PlanFile, Vec<u8>), NotFinite> {
    let v = to_value(&file);
    let Value::Object(m) = &v else { return Err(NotFinite { key: String::new() }) };
    let parts = render::sections(m, &UNHASHED, crate::plan::par::default_threads());
    if parts.iter().any(|(_, r)| r.null) {
        return Err(NotFinite { key: find_null(&v, "").unwrap_or_default() });
    }
    let threads = crate::plan::par::default_threads();
    let hashes = crate::plan::par::map_dynamic(parts.len(), threads, |i| sha256_hex(&parts[i].1.canonical));
    file.section_sha256 = parts.iter().zip(hashes).map(|((k, _), h)| ((*k).to_string(), h)).collect();
    let canon: Vec<(&str, Vec<&[u8]>)> =
        parts.iter().map(|(k, r)| (*k, vec![r.canonical.as_slice()])).collect();
    let pretty: Vec<(&str, &[u8])> = parts.iter().map(|(k, r)| (*k, r.pretty.as_slice())).collect();
    let (hashes, checksum) = seal_records(&mut file, canon);
    let mut pretty = pretty;
    pretty.push(("section_sha256", &hashes.pretty));
    pretty.push(("checksum", &checksum.pretty));
    Ok((file, render::file_text(&pretty)))
}

/// Fills in `file.checksum` over `canon` (every section but the two seal records, any
/// order, each as its canonical text in consecutive pieces) and the section hashes
/// already in `file`; returns both records rendered.
fn seal_records<'a>(file: &mut PlanFile, canon: Vec<(&'a str, Vec<&'a [u8]>)>) -> (Rendered, Rendered) {
    // The checksum covers the section hashes too (every key but itself).
    let hashes = render::section(&serde_json::json!(file.section_sha256));
    let mut all = canon;
    all.push(("section_sha256", vec![hashes.canonical.as_slice()]));
    all.sort_unstable_by(|a, b| a.0.cmp(b.0));
    file.checksum = format!("sha256:{}", object_sha256(all));
    let checksum = render::section(&Value::String(file.checksum.clone()));
    (hashes, checksum)
}

/// What the rendering thread hands to the other one.
enum Piece {
    /// Readable text, to be written (the emptied buffer comes back for reuse).
    Text(Vec<u8>),
    /// Canonical text of the first big section, to be hashed and kept for the checksum.
    Canonical(Vec<u8>),
    /// All of the first big section's text is sent: the second may follow it. (Without
    /// it, as when a value is not finite, the other thread writes nothing of its own.)
    FirstDone,
}

/// The common case: `file` without its trajectory and wrench (taken out into `big`) as a
/// tree of the small sections, the big ones rendered on their own. Fills in the hashes
/// and the checksum of `file` and writes its text to `out`. This thread renders the small
/// sections and the first big one (`trajectory`, about three quarters of the numbers);
/// the other renders the second (`wrench`), then writes the text in pieces of about
/// [`SPILL_BYTES`] as it comes and hashes the first one's canonical pieces, so neither the
/// writes nor the hashes wait for the end, and then writes its own section.
fn seal_split(
    file: &mut PlanFile,
    big: &BigSections<'_>,
    out: &mut (dyn Write + Send),
) -> Result<(), SealError> {
    debug_assert!(file.trajectory == TrajectoryRecord::default() && file.wrench == WrenchRecord::default());
    let (piece_tx, piece_rx) = crossbeam_channel::unbounded::<Piece>();
    // The text buffers go round: a fresh page costs more here than the formatting.
    let (empty_tx, empty_rx) = crossbeam_channel::unbounded::<Vec<u8>>();
    let new_buffer = || Vec::with_capacity(SPILL_BYTES + 4096);
    std::thread::scope(|s| {
        // The second big section, then the writes (the first error is kept; nothing is
        // written after it), and both big sections' canonical pieces, kept for the
        // checksum, and their hashes.
        let other = s.spawn(move || {
            let mut second_text = Vec::with_capacity(2 + big.readable_capacity(1));
            second_text.extend_from_slice(b",\n");
            let mut second: Vec<Vec<u8>> = Vec::new();
            big.render_section_into(1, &mut second_text, |_| {}, |p| second.push(p));
            let mut second_sha = Sha256::new();
            second.iter().for_each(|p| second_sha.update(p));
            let mut failed: Option<std::io::Error> = None;
            let mut first: Vec<Vec<u8>> = Vec::new();
            let mut first_sha = Sha256::new();
            let mut first_done = false;
            let mut write = |buf: &[u8]| {
                if failed.is_none()
                    && let Err(e) = out.write_all(buf)
                {
                    failed = Some(e);
                }
            };
            for piece in piece_rx {
                match piece {
                    Piece::Text(mut buf) => {
                        write(&buf);
                        buf.clear();
                        // Once rendering is over nobody takes it back.
                        let _ = empty_tx.send(buf);
                    }
                    Piece::Canonical(piece) => {
                        first_sha.update(&piece);
                        first.push(piece);
                    }
                    Piece::FirstDone => first_done = true,
                }
            }
            if first_done {
                write(&second_text);
            }
            let hashes = [hex(&first_sha.finalize()), hex(&second_sha.finalize())];
            (failed, [first, second], hashes, out)
        });
        let v = to_value(file);
        let Value::Object(m) = &v else { return Err(NotFinite { key: String::new() }.into()) };
        let [t, w] = big.keys();
        let mut skip = UNHASHED.to_vec();
        skip.extend([t, w]);
        let small = render::sections(m, &skip, 1);
        // The big sections hold no null, so the first null by key path is the same in this
        // tree as in the whole file's.
        if small.iter().any(|(_, r)| r.null) {
            return Err(NotFinite { key: find_null(&v, "").unwrap_or_default() }.into());
        }
        // The text: the small sections in reading order, all of which come before the
        // big ones, then the big ones, then the seal records.
        let head: Vec<(&str, &[u8])> = small.iter().map(|(k, r)| (*k, r.pretty.as_slice())).collect();
        let head_len = head.iter().map(|(k, p)| k.len() + p.len() + 8).sum::<usize>();
        let mut text = Vec::with_capacity(head_len + 2 * SPILL_BYTES);
        render::entries_into(&mut text, &head);
        debug_assert!(head.iter().all(|(k, _)| render::reads_before(k, t)));
        text.extend_from_slice(b",\n");
        // The other thread holds the receiver until every piece is sent.
        let send = |p: Piece| {
            let _ = piece_tx.send(p);
        };
        big.render_section_into(
            0,
            &mut text,
            |buf| {
                if buf.len() >= SPILL_BYTES {
                    let empty = empty_rx.try_recv().unwrap_or_else(|_| new_buffer());
                    send(Piece::Text(std::mem::replace(buf, empty)));
                }
            },
            |piece| send(Piece::Canonical(piece)),
        );
        // The rest of this section's text goes before the other's.
        send(Piece::Text(std::mem::take(&mut text)));
        send(Piece::FirstDone);
        drop(piece_tx);
        let small_hashes: Vec<String> = small.iter().map(|(_, r)| sha256_hex(&r.canonical)).collect();
        // A panic on the other thread is a bug there: pass it on.
        let (failed, pieces, big_hashes, out) = other.join().unwrap_or_else(|e| std::panic::resume_unwind(e));
        file.section_sha256 = small
            .iter()
            .map(|(k, _)| (*k).to_string())
            .zip(small_hashes)
            .chain([t, w].into_iter().map(str::to_string).zip(big_hashes))
            .collect();
        let mut canon: Vec<(&str, Vec<&[u8]>)> =
            small.iter().map(|(k, r)| (*k, vec![r.canonical.as_slice()])).collect();
        canon
            .extend([t, w].into_iter().zip(&pieces).map(|(k, p)| (k, p.iter().map(Vec::as_slice).collect())));
        let (hashes, checksum) = seal_records(file, canon);
        for (k, r) in [("section_sha256", &hashes), ("checksum", &checksum)] {
            text.extend_from_slice(b",\n");
            render::entry_into(&mut text, k, &r.pretty);
        }
        text.extend_from_slice(b"\n}\n");
        if let Some(e) = failed {
            return Err(e.into());
        }
        Ok(out.write_all(&text)?)
    })
}
