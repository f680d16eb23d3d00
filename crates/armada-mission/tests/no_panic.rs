//! Property tests: no input makes a reader panic. Random text, and valid documents with
//! random cuts, insertions and swaps, go through every parser; each must return a value or an
//! error, never unwind.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

use armada_mission::document::{self, Format};
use proptest::prelude::*;

const FIG8: &str = include_str!("../../../examples/fig8.feature.data");
const FIG8_TOML: &str = include_str!("../../../examples/fig8.toml");
const TEAM: &str = include_str!("../../../examples/team.toml");
const BIDDER: &str = include_str!("../../../../shared/missionlab/sample-type-I-bidder.cdl");
const NMC: &str = include_str!("../../../../shared/missionlab/sample-type-I-nmc.cdl");

/// Every reader, on the same text.
fn read_everything(text: &str) {
    for format in [Format::FeatureData, Format::Cdl, Format::Toml, Format::Json] {
        if let Ok(doc) = document::parse(format, "fuzz", text) {
            let _ = doc.validate();
            let _ = document::summary(&doc, format);
        }
    }
}

/// A document with one random edit: a cut, a duplicated slice, or a swapped character.
fn mutated(base: &'static str) -> impl Strategy<Value = String> {
    let n = base.len();
    (0..n, 0..n, 0u8..3, any::<char>()).prop_map(move |(a, b, kind, c)| {
        let (lo, hi) = (a.min(b), a.max(b));
        let fix = |i: usize| (0..=i).rev().find(|&j| base.is_char_boundary(j)).unwrap_or(0);
        let (lo, hi) = (fix(lo), fix(hi));
        match kind {
            0 => format!("{}{}", &base[..lo], &base[hi..]),
            1 => format!("{}{}{}", &base[..hi], &base[lo..hi], &base[hi..]),
            _ => format!("{}{c}{}", &base[..lo], &base[lo..]),
        }
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1500))]

    #[test]
    fn random_text_never_panics(text in "\\PC{0,200}") {
        read_everything(&text);
    }

    #[test]
    fn edited_requests_never_panic(text in prop_oneof![mutated(FIG8), mutated(FIG8_TOML)]) {
        read_everything(&text);
    }

    #[test]
    fn edited_teams_and_cdl_never_panic(text in prop_oneof![mutated(TEAM), mutated(BIDDER), mutated(NMC)]) {
        read_everything(&text);
    }
}
