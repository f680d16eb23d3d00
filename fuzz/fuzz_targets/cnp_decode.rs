//! Fuzz target: decoding CNP messages, binary and JSON. Whatever decodes must encode back to
//! the same bytes, and survive the other form.

#![no_main]

use armada_cnp::codec;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(m) = codec::decode(data) {
        assert_eq!(codec::encode(&m), data, "binary re-encoding differs");
        let json = codec::to_json(&m);
        assert_eq!(codec::from_json(&json).as_ref(), Ok(&m), "JSON round trip of {json}");
    }
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(m) = codec::from_json(text) {
            assert!(m.is_sound());
            assert_eq!(codec::decode(&codec::encode(&m)).as_ref(), Ok(&m), "binary round trip");
        }
    }
});
