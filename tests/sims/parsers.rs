//! The simulators' own readers of what their peers send never panic on arbitrary bytes
//! and accept exactly what the protocols define.

use orbitrig::bridge::sim::motion_feed::{MOTION_FEED_LEN, MotionSample};
use orbitrig::bridge::sim::rdt::{Request, parse_request};
use orbitrig::bridge::sim::rsi_doc::parse_sen;
use proptest::prelude::*;

use crate::support::sen;

proptest! {
    #[test]
    fn sen_reader_never_panics(bytes in proptest::collection::vec(any::<u8>(), 0..600)) {
        let _ = parse_sen(&bytes, "ImFree");
    }

    #[test]
    fn sen_reader_never_panics_on_near_documents(cut in 0usize..200, flip in 0usize..200, b in any::<u8>()) {
        let mut doc = sen("ImFree", [1.5, -2.0, 0.0, 3.25, 0.0, -0.5], 4711).into_bytes();
        if flip < doc.len() {
            doc[flip] = b;
        }
        doc.truncate(cut.max(1));
        let _ = parse_sen(&doc, "ImFree");
    }

    #[test]
    fn sen_reader_reads_every_valid_reply(ak in proptest::array::uniform6(-1e3f64..1e3), ipoc in any::<u64>()) {
        let r = parse_sen(sen("ImFree", ak, ipoc).as_bytes(), "ImFree").unwrap();
        prop_assert_eq!(r.ipoc, ipoc);
        prop_assert_eq!(r.ak_deg, ak);
    }

    #[test]
    fn rdt_request_reader_never_panics(bytes in proptest::collection::vec(any::<u8>(), 0..16)) {
        if let Ok(req) = parse_request(&bytes) {
            prop_assert_eq!(bytes.len(), 8);
            prop_assert_eq!(&bytes[0..2], &[0x12, 0x34]);
            let cmd = u16::from_be_bytes([bytes[2], bytes[3]]);
            let want = match cmd { 0 => Request::Stop, 2 => Request::Start { count: u32::from_be_bytes([bytes[4], bytes[5], bytes[6], bytes[7]]) }, _ => Request::SetBias };
            prop_assert_eq!(req, want);
        }
    }

    #[test]
    fn motion_feed_reader_never_panics(bytes in proptest::collection::vec(any::<u8>(), 0..200)) {
        if let Some(s) = MotionSample::decode(&bytes) {
            prop_assert_eq!(bytes.len(), MOTION_FEED_LEN);
            prop_assert!(s.axes_deg.iter().chain(&s.velocity_deg_s).chain(&s.acceleration_deg_s2).all(|a| a.is_finite()));
        }
    }
}
