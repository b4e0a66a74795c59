//! The two RSI documents: the KRC's `<Rob Type="KUKA">` (parsed) and our `<Sen Type="...">`
//! reply (formatted), both without allocating.
//!
//! The parser is hand-written and tolerant of what a KRC may add (an XML declaration,
//! comments, elements and attributes it does not know, such as `RSol`, `EIPos` or digital
//! I/O, in any order), strict about what the bridge uses: `AIPos` and `ASPos` with all of
//! A1..A6, `IPOC` with a decimal counter, each at most once, numbers finite; `RIst` and
//! `Delay` are read when present. Anything else — bytes that are not well-formed, another
//! root, another `Type` — is an error, never a panic (fuzzed in the tests).

use core::fmt::Write as _;

use crate::model::robot::N_JOINTS;

/// What the KRC reported in one datagram.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobFrame {
    /// `RIst` X, Y, Z (mm), A, B, C (deg), if sent.
    pub rist: Option<[f64; 6]>,
    /// `AIPos` A1..A6: actual axis positions (deg).
    pub aipos_deg: [f64; N_JOINTS],
    /// `ASPos` A1..A6: commanded axis positions (deg).
    pub aspos_deg: [f64; N_JOINTS],
    /// `Delay D`: late packets the KRC counted, if sent.
    pub delay: Option<u64>,
    /// `IPOC` as a number.
    pub ipoc: u64,
    /// `IPOC` exactly as sent (leading/trailing blanks trimmed), echoed in the reply.
    ipoc_text: [u8; 20],
    ipoc_len: u8,
}

impl RobFrame {
    /// The IPOC digits as received.
    pub fn ipoc_text(&self) -> &[u8] {
        &self.ipoc_text[..self.ipoc_len as usize]
    }
}

/// Why a datagram is not a usable `<Rob>` document.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum RobError {
    /// Not well-formed at this byte offset.
    #[error("malformed XML at byte {0}")]
    Syntax(usize),
    /// The root element is not `Rob`.
    #[error("the root element is not <Rob>")]
    NotRob,
    /// `<Rob Type>` missing or not the configured one.
    #[error("<Rob Type> is not the expected one")]
    WrongType,
    /// A required element or attribute is missing.
    #[error("{0} missing")]
    Missing(&'static str),
    /// An element the bridge reads appears twice.
    #[error("{0} appears twice")]
    Duplicate(&'static str),
    /// A value is not a finite number (or IPOC/Delay not an unsigned integer).
    #[error("{0} is not a valid number")]
    BadNumber(&'static str),
}

const AXES: [&[u8]; N_JOINTS] = [b"A1", b"A2", b"A3", b"A4", b"A5", b"A6"];
const CART: [&[u8]; 6] = [b"X", b"Y", b"Z", b"A", b"B", b"C"];
/// Nesting of unknown elements the parser follows before giving up.
const MAX_DEPTH: usize = 8;

struct Cursor<'a> {
    b: &'a [u8],
    i: usize,
}

fn is_name_start(c: u8) -> bool {
    c.is_ascii_alphabetic() || c == b'_' || c == b':'
}

fn is_name(c: u8) -> bool {
    is_name_start(c) || c.is_ascii_digit() || c == b'-' || c == b'.'
}

impl<'a> Cursor<'a> {
    fn err<T>(&self) -> Result<T, RobError> {
        Err(RobError::Syntax(self.i))
    }

    fn peek(&self) -> Option<u8> {
        self.b.get(self.i).copied()
    }

    fn starts(&self, s: &[u8]) -> bool {
        self.b.get(self.i..).is_some_and(|r| r.starts_with(s))
    }

    fn skip_ws(&mut self) {
        while self.peek().is_some_and(|c| c.is_ascii_whitespace()) {
            self.i += 1;
        }
    }

    /// Skips past the next occurrence of `end`.
    fn skip_past(&mut self, end: &[u8]) -> Result<(), RobError> {
        let rest = &self.b[self.i..];
        match rest.windows(end.len()).position(|w| w == end) {
            Some(k) => {
                self.i += k + end.len();
                Ok(())
            }
            None => self.err(),
        }
    }

    /// Whitespace, comments and processing instructions between elements.
    fn skip_misc(&mut self) -> Result<(), RobError> {
        loop {
            self.skip_ws();
            if self.starts(b"<!--") {
                self.i += 4;
                self.skip_past(b"-->")?;
            } else if self.starts(b"<?") {
                self.i += 2;
                self.skip_past(b"?>")?;
            } else {
                return Ok(());
            }
        }
    }

    fn name(&mut self) -> Result<&'a [u8], RobError> {
        let start = self.i;
        if !self.peek().is_some_and(is_name_start) {
            return self.err();
        }
        while self.peek().is_some_and(is_name) {
            self.i += 1;
        }
        Ok(&self.b[start..self.i])
    }

    /// Reads the attributes of a start tag after its name, calling `f(name, value)` for
    /// each; returns whether the tag was self-closing (`/>`).
    fn attributes(
        &mut self,
        mut f: impl FnMut(&'a [u8], &'a [u8]) -> Result<(), RobError>,
    ) -> Result<bool, RobError> {
        loop {
            let had_ws = self.peek().is_some_and(|c| c.is_ascii_whitespace());
            self.skip_ws();
            match self.peek() {
                Some(b'>') => {
                    self.i += 1;
                    return Ok(false);
                }
                Some(b'/') => {
                    self.i += 1;
                    if self.peek() != Some(b'>') {
                        return self.err();
                    }
                    self.i += 1;
                    return Ok(true);
                }
                Some(_) if had_ws => {
                    let name = self.name()?;
                    self.skip_ws();
                    if self.peek() != Some(b'=') {
                        return self.err();
                    }
                    self.i += 1;
                    self.skip_ws();
                    let quote = match self.peek() {
                        Some(q @ (b'"' | b'\'')) => q,
                        _ => return self.err(),
                    };
                    self.i += 1;
                    let start = self.i;
                    while let Some(c) = self.peek() {
                        if c == quote {
                            break;
                        }
                        if c == b'<' {
                            return self.err();
                        }
                        self.i += 1;
                    }
                    if self.peek() != Some(quote) {
                        return self.err();
                    }
                    let value = &self.b[start..self.i];
                    self.i += 1;
                    f(name, value)?;
                }
                _ => return self.err(),
            }
        }
    }

    /// The end tag `</name>`.
    fn end_tag(&mut self, name: &[u8]) -> Result<(), RobError> {
        if !self.starts(b"</") {
            return self.err();
        }
        self.i += 2;
        if self.name()? != name {
            return self.err();
        }
        self.skip_ws();
        if self.peek() != Some(b'>') {
            return self.err();
        }
        self.i += 1;
        Ok(())
    }

    /// Character data up to the next `<` (must not contain `&`: the bridge reads no entity).
    fn text(&mut self) -> Result<&'a [u8], RobError> {
        let start = self.i;
        while let Some(c) = self.peek() {
            if c == b'<' {
                return Ok(&self.b[start..self.i]);
            }
            if c == b'&' {
                return self.err();
            }
            self.i += 1;
        }
        self.err()
    }

    /// The content of an element the bridge does not read, up to and including its end tag.
    fn skip_content(&mut self, name: &[u8], depth: usize) -> Result<(), RobError> {
        if depth > MAX_DEPTH {
            return self.err();
        }
        loop {
            self.text()?;
            if self.starts(b"</") {
                return self.end_tag(name);
            }
            if self.starts(b"<!--") || self.starts(b"<?") {
                self.skip_misc()?;
                continue;
            }
            self.i += 1; // '<'
            let child = self.name()?;
            if !self.attributes(|_, _| Ok(()))? {
                self.skip_content(child, depth + 1)?;
            }
        }
    }
}

fn trim(s: &[u8]) -> &[u8] {
    let start = s.iter().position(|c| !c.is_ascii_whitespace()).unwrap_or(s.len());
    let end = s.iter().rposition(|c| !c.is_ascii_whitespace()).map_or(start, |e| e + 1);
    &s[start..end]
}

fn number(s: &[u8], what: &'static str) -> Result<f64, RobError> {
    let s = core::str::from_utf8(trim(s)).map_err(|_| RobError::BadNumber(what))?;
    // Rust also parses "inf" and "NaN": neither is a position.
    match s.parse::<f64>() {
        Ok(x) if x.is_finite() && !s.is_empty() => Ok(x),
        _ => Err(RobError::BadNumber(what)),
    }
}

fn unsigned(s: &[u8], what: &'static str) -> Result<u64, RobError> {
    let s = trim(s);
    if s.is_empty() || s.len() > 20 || !s.iter().all(u8::is_ascii_digit) {
        return Err(RobError::BadNumber(what));
    }
    core::str::from_utf8(s).ok().and_then(|s| s.parse().ok()).ok_or(RobError::BadNumber(what))
}

/// Six named attributes into `out`; `seen` marks which were present.
fn six(
    names: &[&[u8]; 6],
    what: &'static str,
    name: &[u8],
    value: &[u8],
    out: &mut [f64; 6],
    seen: &mut [bool; 6],
) -> Result<(), RobError> {
    if let Some(k) = names.iter().position(|n| *n == name) {
        if seen[k] {
            return Err(RobError::Duplicate(what));
        }
        out[k] = number(value, what)?;
        seen[k] = true;
    }
    Ok(())
}

/// Parses one `<Rob>` datagram; `rob_type` is the expected `Type` attribute.
pub fn parse_rob(bytes: &[u8], rob_type: &str) -> Result<RobFrame, RobError> {
    let mut c = Cursor { b: bytes, i: 0 };
    c.skip_misc()?;
    if c.peek() != Some(b'<') {
        return c.err();
    }
    c.i += 1;
    if c.name()? != b"Rob" {
        return Err(RobError::NotRob);
    }
    let mut type_ok = false;
    let mut type_seen = false;
    let self_closing = c.attributes(|n, v| {
        if n.eq_ignore_ascii_case(b"Type") {
            if type_seen {
                return Err(RobError::Duplicate("Rob Type"));
            }
            type_seen = true;
            type_ok = v == rob_type.as_bytes();
        }
        Ok(())
    })?;
    if !type_ok {
        return Err(RobError::WrongType);
    }
    if self_closing {
        return Err(RobError::Missing("AIPos"));
    }
    let mut rist = [0.0; 6];
    let (mut aipos, mut aspos) = ([0.0; N_JOINTS], [0.0; N_JOINTS]);
    let (mut rist_seen, mut aipos_seen, mut aspos_seen) = ([false; 6], [false; 6], [false; 6]);
    let (mut has_rist, mut has_aipos, mut has_aspos) = (false, false, false);
    let mut delay: Option<u64> = None;
    let mut ipoc: Option<(u64, [u8; 20], u8)> = None;
    loop {
        c.skip_misc()?;
        let text = c.text()?;
        if !trim(text).is_empty() {
            return Err(RobError::Syntax(c.i));
        }
        if c.starts(b"</") {
            c.end_tag(b"Rob")?;
            break;
        }
        if c.starts(b"<!--") || c.starts(b"<?") {
            continue;
        }
        c.i += 1;
        let name = c.name()?;
        let closed = match name {
            b"AIPos" | b"ASPos" | b"RIst" => {
                let (names, what, out, seen, has): (_, &'static str, _, _, _) = match name {
                    b"AIPos" => (&AXES, "AIPos", &mut aipos, &mut aipos_seen, &mut has_aipos),
                    b"ASPos" => (&AXES, "ASPos", &mut aspos, &mut aspos_seen, &mut has_aspos),
                    _ => (&CART, "RIst", &mut rist, &mut rist_seen, &mut has_rist),
                };
                if *has {
                    return Err(RobError::Duplicate(what));
                }
                *has = true;
                c.attributes(|n, v| six(names, what, n, v, out, seen))?
            }
            b"Delay" => {
                if delay.is_some() {
                    return Err(RobError::Duplicate("Delay"));
                }
                let mut d = None;
                let closed = c.attributes(|n, v| {
                    if n == b"D" {
                        d = Some(unsigned(v, "Delay D")?);
                    }
                    Ok(())
                })?;
                delay = Some(d.ok_or(RobError::Missing("Delay D"))?);
                closed
            }
            b"IPOC" => {
                if ipoc.is_some() {
                    return Err(RobError::Duplicate("IPOC"));
                }
                if c.attributes(|_, _| Ok(()))? {
                    return Err(RobError::BadNumber("IPOC"));
                }
                let t = trim(c.text()?);
                let n = unsigned(t, "IPOC")?;
                let mut digits = [0u8; 20];
                digits[..t.len()].copy_from_slice(t);
                ipoc = Some((n, digits, t.len() as u8));
                c.end_tag(b"IPOC")?;
                true
            }
            _ => c.attributes(|_, _| Ok(()))?,
        };
        if !closed {
            // Content of a data element (ignored) or of an unknown one.
            c.skip_content(name, 1)?;
        }
    }
    // Nothing but blanks (or the NUL padding some stacks add) after the root.
    if bytes[c.i..].iter().any(|&b| !(b.is_ascii_whitespace() || b == 0)) {
        return Err(RobError::Syntax(c.i));
    }
    if !has_aipos || aipos_seen.contains(&false) {
        return Err(RobError::Missing("AIPos A1..A6"));
    }
    if !has_aspos || aspos_seen.contains(&false) {
        return Err(RobError::Missing("ASPos A1..A6"));
    }
    if has_rist && rist_seen.contains(&false) {
        return Err(RobError::Missing("RIst X..C"));
    }
    let (ipoc, ipoc_text, ipoc_len) = ipoc.ok_or(RobError::Missing("IPOC"))?;
    Ok(RobFrame {
        rist: has_rist.then_some(rist),
        aipos_deg: aipos,
        aspos_deg: aspos,
        delay,
        ipoc,
        ipoc_text,
        ipoc_len,
    })
}

/// Size of the reply buffer: the longest reply (32-character Type, six corrections of
/// ±720 deg with 9 decimals, a 20-digit IPOC) is about 210 bytes.
pub const SEN_CAPACITY: usize = 256;

/// A reply could not be formatted (a non-finite correction: never sent).
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("the correction cannot be formatted")]
pub struct SenError;

struct Buf<'a> {
    b: &'a mut [u8; SEN_CAPACITY],
    n: usize,
}

impl core::fmt::Write for Buf<'_> {
    fn write_str(&mut self, s: &str) -> core::fmt::Result {
        let end = self.n + s.len();
        if end > self.b.len() {
            return Err(core::fmt::Error);
        }
        self.b[self.n..end].copy_from_slice(s.as_bytes());
        self.n = end;
        Ok(())
    }
}

/// Writes `<Sen Type="sen_type"><AK A1=".." .. A6=".."/><IPOC>ipoc</IPOC></Sen>` into `out`
/// and returns its length. Corrections are in degrees with 9 decimals: RSI reads them as
/// DOUBLE, and at 6 decimals the 1e-6 deg rounding steps, which the drives turn into
/// acceleration (twice differenced at 250 Hz and seen through the 1.6 m arm of A1, about
/// 0.03 N at the SITS — half of γ_M), would be noise of our making. The IPOC is the
/// received text, verbatim.
pub fn format_sen(
    out: &mut [u8; SEN_CAPACITY],
    sen_type: &str,
    ak_deg: &[f64; N_JOINTS],
    ipoc_text: &[u8],
) -> Result<usize, SenError> {
    if ak_deg.iter().any(|a| !a.is_finite() || a.abs() > 1e6)
        || ipoc_text.is_empty()
        || !ipoc_text.iter().all(u8::is_ascii_digit)
    {
        return Err(SenError);
    }
    let ipoc = core::str::from_utf8(ipoc_text).map_err(|_| SenError)?;
    let mut w = Buf { b: out, n: 0 };
    let r = (|| {
        write!(w, "<Sen Type=\"{sen_type}\"><AK")?;
        for (i, a) in ak_deg.iter().enumerate() {
            // -0.000000 would read oddly; it is the same correction.
            let a = if *a == 0.0 { 0.0 } else { *a };
            write!(w, " A{}=\"{a:.9}\"", i + 1)?;
        }
        write!(w, "/><IPOC>{ipoc}</IPOC></Sen>")
    })();
    r.map_err(|_| SenError)?;
    Ok(w.n)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    const KRC: &str = "<Rob Type=\"KUKA\">\r\n<RIst X=\"1340.0\" Y=\"0.0\" Z=\"1810.0\" A=\"0.0\" B=\"90.0\" C=\"0.0\"/>\r\n\
        <RSol X=\"1340.0\" Y=\"0.0\" Z=\"1810.0\" A=\"0.0\" B=\"90.0\" C=\"0.0\"/>\r\n\
        <AIPos A1=\"0.001\" A2=\"-90.0\" A3=\"90.0\" A4=\"0.0\" A5=\"0.0\" A6=\"-0.5\"/>\r\n\
        <ASPos A1=\"0.0\" A2=\"-90.0\" A3=\"90.0\" A4=\"0.0\" A5=\"0.0\" A6=\"-0.5\"/>\r\n\
        <EIPos E1=\"0.0\" E2=\"0.0\"/><Delay D=\"3\"/><Digout o1=\"0\" o2=\"1\"/>\r\n\
        <IPOC>0004224880</IPOC>\r\n</Rob>";

    #[test]
    fn a_krc_datagram_parses() {
        let f = parse_rob(KRC.as_bytes(), "KUKA").unwrap();
        assert_eq!(f.aipos_deg, [0.001, -90.0, 90.0, 0.0, 0.0, -0.5]);
        assert_eq!(f.aspos_deg, [0.0, -90.0, 90.0, 0.0, 0.0, -0.5]);
        assert_eq!(f.rist, Some([1340.0, 0.0, 1810.0, 0.0, 90.0, 0.0]));
        assert_eq!(f.delay, Some(3));
        assert_eq!(f.ipoc, 4_224_880);
        assert_eq!(f.ipoc_text(), b"0004224880");
    }

    #[test]
    fn declaration_comments_other_order_single_quotes_and_upper_case_type_are_fine() {
        let doc = "<?xml version=\"1.0\"?>\n<!-- krc --><Rob TYPE='KUKA'><IPOC> 7 </IPOC><!-- x -->\
            <ASPos A6='6' A5='5' A4='4' A3='3' A2='2' A1='1'/><AIPos A1=\"1\" A2=\"2\" A3=\"3\" A4=\"4\" \
            A5=\"5\" A6=\"6\" E1=\"9\"></AIPos><Tech C11=\"1\"><T21>x</T21></Tech></Rob>\0\0";
        let f = parse_rob(doc.as_bytes(), "KUKA").unwrap();
        assert_eq!(f.aspos_deg, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        assert_eq!(f.ipoc_text(), b"7");
        assert_eq!((f.delay, f.rist), (None, None));
    }

    #[test]
    fn broken_documents_are_errors() {
        let swap = |a: &str, b: &str| KRC.replacen(a, b, 1);
        let cases = [
            (swap("Type=\"KUKA\"", "Type=\"ABB\""), RobError::WrongType),
            (swap("<Rob Type=\"KUKA\">", "<Rob>"), RobError::WrongType),
            (swap("A3=\"90.0\"", "A3=\"nan\""), RobError::BadNumber("AIPos")),
            (swap("A3=\"90.0\"", "A3=\"\""), RobError::BadNumber("AIPos")),
            (swap(" A4=\"0.0\"", ""), RobError::Missing("AIPos A1..A6")),
            (swap("<IPOC>0004224880</IPOC>", ""), RobError::Missing("IPOC")),
            (swap("0004224880", "-4"), RobError::BadNumber("IPOC")),
            (swap("0004224880", "123456789012345678901"), RobError::BadNumber("IPOC")),
            (swap("<Delay D=\"3\"/>", "<Delay D=\"3\"/><Delay D=\"4\"/>"), RobError::Duplicate("Delay")),
            (swap("D=\"3\"", "D=\"-3\""), RobError::BadNumber("Delay D")),
            (KRC.replace("Rob", "Sen"), RobError::NotRob),
        ];
        for (doc, want) in cases {
            assert_eq!(parse_rob(doc.as_bytes(), "KUKA"), Err(want), "{doc}");
        }
        for doc in [
            &KRC[..KRC.len() - 3],
            &swap("</Rob>", "</Rob><Rob/>"),
            &swap("<IPOC>", "<IPOC>&amp;"),
            &swap("<Digout", "<Digout><x>"),
            &swap("</Rob>", "junk</Rob>"),
            "",
            "<",
            "<Rob Type=\"KUKA\"",
        ] {
            assert!(matches!(parse_rob(doc.as_bytes(), "KUKA"), Err(RobError::Syntax(_))), "{doc}");
        }
    }

    #[test]
    fn a_reply_is_the_documented_document() {
        let mut buf = [0u8; SEN_CAPACITY];
        let n = format_sen(&mut buf, "ImFree", &[0.0, -0.0, 1.5, -2.25, 1e-7, 123.456789], b"0004224880")
            .unwrap();
        assert_eq!(
            core::str::from_utf8(&buf[..n]).unwrap(),
            "<Sen Type=\"ImFree\"><AK A1=\"0.000000000\" A2=\"0.000000000\" A3=\"1.500000000\" \
             A4=\"-2.250000000\" A5=\"0.000000100\" A6=\"123.456789000\"/><IPOC>0004224880</IPOC></Sen>"
        );
        assert_eq!(format_sen(&mut buf, "ImFree", &[f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0], b"1"), Err(SenError));
        assert_eq!(format_sen(&mut buf, "ImFree", &[0.0; 6], b"1a"), Err(SenError));
        // The longest: a 32-character type, corrections of -720 deg, a 20-digit IPOC.
        let t = "T".repeat(32);
        assert!(format_sen(&mut buf, &t, &[-720.123456; 6], b"18446744073709551615").is_ok());
        assert!(format_sen(&mut buf, &t, &[-999_999.5; 6], b"18446744073709551615").is_ok());
    }

    fn rob_doc(aipos: [f64; 6], aspos: [f64; 6], delay: u32, ipoc: u64) -> String {
        let axes = |tag: &str, v: [f64; 6]| {
            let mut s = format!("<{tag}");
            for (i, x) in v.iter().enumerate() {
                s += &format!(" A{}=\"{x}\"", i + 1);
            }
            s + "/>"
        };
        format!(
            "<Rob Type=\"KUKA\"><RIst X=\"0\" Y=\"0\" Z=\"0\" A=\"0\" B=\"0\" C=\"0\"/>{}{}<Delay D=\"{delay}\"/><IPOC>{ipoc}</IPOC></Rob>",
            axes("AIPos", aipos),
            axes("ASPos", aspos)
        )
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 4000, ..ProptestConfig::default() })]

        /// Arbitrary bytes: an error or a frame, never a panic.
        #[test]
        fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..600)) {
            let _ = parse_rob(&bytes, "KUKA");
        }

        /// A valid document with bytes changed, cut or inserted anywhere: never a panic,
        /// and whatever parses still carries finite numbers.
        #[test]
        fn mutated_documents_never_panic(
            seed in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>(), 0u8..3), 1..8),
            cut in any::<prop::sample::Index>(),
        ) {
            let mut doc = KRC.as_bytes().to_vec();
            for (at, byte, op) in seed {
                let i = at.index(doc.len().max(1)).min(doc.len().saturating_sub(1));
                match op {
                    0 if !doc.is_empty() => doc[i] = byte,
                    1 => doc.insert(i, byte),
                    _ if !doc.is_empty() => { doc.remove(i); }
                    _ => {}
                }
            }
            let cut = cut.index(doc.len() + 1);
            for d in [&doc[..], &doc[..cut]] {
                if let Ok(f) = parse_rob(d, "KUKA") {
                    prop_assert!(f.aipos_deg.iter().chain(&f.aspos_deg).all(|x| x.is_finite()));
                }
            }
        }

        /// Generated documents parse back to their values.
        #[test]
        fn generated_documents_round_trip(
            aipos in proptest::array::uniform6(-400.0f64..400.0),
            aspos in proptest::array::uniform6(-400.0f64..400.0),
            delay in any::<u32>(),
            ipoc in any::<u64>(),
        ) {
            let f = parse_rob(rob_doc(aipos, aspos, delay, ipoc).as_bytes(), "KUKA").unwrap();
            prop_assert_eq!(f.aipos_deg, aipos);
            prop_assert_eq!(f.aspos_deg, aspos);
            prop_assert_eq!(f.delay, Some(delay as u64));
            prop_assert_eq!(f.ipoc, ipoc);
        }

        /// Every finite correction formats, and the text reads back within 5e-7 deg.
        #[test]
        fn replies_carry_the_correction(ak in proptest::array::uniform6(-720.0f64..720.0), ipoc in any::<u64>()) {
            let mut buf = [0u8; SEN_CAPACITY];
            let digits = ipoc.to_string();
            let n = format_sen(&mut buf, "ImFree", &ak, digits.as_bytes()).unwrap();
            let text = core::str::from_utf8(&buf[..n]).unwrap();
            for (i, a) in ak.iter().enumerate() {
                let key = format!("A{}=\"", i + 1);
                let v: f64 = text.split(&key).nth(1).unwrap().split('"').next().unwrap().parse().unwrap();
                prop_assert!((v - a).abs() <= 5e-7);
            }
            let want = format!("<IPOC>{digits}</IPOC></Sen>");
            prop_assert!(text.ends_with(&want));
        }
    }
}
