//! Fuzz target: every armada document as `validate` reads it (requests in TOML and JSON, teams,
//! missions, plans, CDL), by content and by each format. Never a panic; what parses summarises
//! and validates.

#![no_main]

use armada_mission::document::{self, Document, Format};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    for format in [Format::Toml, Format::Json, Format::Cdl, Format::FeatureData] {
        if let Ok(doc) = document::parse(format, "fuzz", text) {
            let _ = document::summary(&doc, format);
            match &doc {
                Document::Mission(m) => {
                    let _ = armada_mission::validate_mission(m);
                }
                Document::Plan(p) => {
                    let _ = p.validate();
                    let _ = p.to_toml();
                }
                _ => {}
            }
        }
    }
    let _ = document::detect_format("fuzz", text);
    let _ = armada_mission::Team::from_toml(text);
});
