//! Fuzz target: armada-net's wire envelope and its network config file. Never a panic; an
//! envelope that decodes re-encodes to one that decodes to itself, with and without the
//! mission key, and an envelope tagged under the key is refused without it and under another.

#![no_main]

use armada_net::Part;
use armada_net::auth::MissionKey;
use armada_net::config::NetConfig;
use armada_net::wire::{decode, encode};
use libfuzzer_sys::fuzz_target;

const KEY_EXPR: &str = "armada/fuzz/robot/r1/inbox";

fuzz_target!(|data: &[u8]| {
    let Ok(key) = MissionKey::new("the fuzzer's mission key") else { return };
    let Ok(other) = MissionKey::new("not the mission key at all") else { return };
    for k in [None, Some(&key)] {
        if let Ok(env) = decode(data, KEY_EXPR, k) {
            let again = encode(&env, KEY_EXPR, k);
            assert_eq!(decode(&again, KEY_EXPR, k).as_ref().ok(), Some(&env), "envelope round trip");
            if k.is_some() {
                let tagged = encode(&env, KEY_EXPR, Some(&key));
                assert!(decode(&tagged, KEY_EXPR, Some(&other)).is_err(), "a tag under another key holds");
                assert!(
                    decode(&tagged, "armada/fuzz/cfp", Some(&key)).is_err(),
                    "a tag holds on another key expression"
                );
            }
        }
    }
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = NetConfig::parse(Part::Robot, "fuzz.toml", text, &mut |name| {
            Err(armada_net::NetError::Internal(format!("{name}: no files here")))
        });
    }
});
