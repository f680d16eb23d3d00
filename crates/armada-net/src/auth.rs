//! Message authentication: the mission key, HMAC-SHA256 tags over the encoded message and the
//! key expression it was published on, and the replay guard (each sender's life and a window
//! of its message counter).

use hmac::{Hmac, Mac};
use sha2::Sha256;
use std::collections::BTreeMap;
use std::fmt;

/// The environment variable that gives the mission key.
pub const KEY_ENV: &str = "ARMADA_MISSION_KEY";

/// How many messages behind the newest of a sender may still arrive (out of order) and be
/// taken.
pub const REPLAY_WINDOW: u64 = 1024;

/// The shortest mission key taken.
pub const MIN_KEY_LEN: usize = 16;

/// A mission key: a secret every process of the mission shares. Never printed.
#[derive(Clone, PartialEq, Eq)]
pub struct MissionKey(Vec<u8>);

impl fmt::Debug for MissionKey {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("MissionKey(..)")
    }
}

/// A mission key too short to be taken.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("expected a mission key of at least {MIN_KEY_LEN} characters, found {found}")]
pub struct KeyTooShort {
    /// The key's length in bytes (its characters, for an ASCII key).
    pub found: usize,
}

impl MissionKey {
    /// A key from its text, at least [`MIN_KEY_LEN`] bytes.
    pub fn new(text: &str) -> Result<MissionKey, KeyTooShort> {
        if text.len() < MIN_KEY_LEN {
            return Err(KeyTooShort { found: text.len() });
        }
        Ok(MissionKey(text.as_bytes().to_vec()))
    }

    fn mac(&self, key_expr: &str, body: &[u8]) -> Hmac<Sha256> {
        #[allow(clippy::expect_used)] // HMAC takes a key of any length
        let mut m = Hmac::<Sha256>::new_from_slice(&self.0).expect("HMAC takes any key length");
        m.update(b"armada-net/1\0");
        m.update(&(key_expr.len() as u32).to_le_bytes());
        m.update(key_expr.as_bytes());
        m.update(body);
        m
    }

    /// The tag of `body` published on `key_expr`.
    pub fn tag(&self, key_expr: &str, body: &[u8]) -> [u8; 32] {
        self.mac(key_expr, body).finalize().into_bytes().into()
    }

    /// Whether `tag` is the tag of `body` on `key_expr` (compared in constant time).
    pub fn verify(&self, key_expr: &str, body: &[u8], tag: &[u8]) -> bool {
        self.mac(key_expr, body).verify_slice(tag).is_ok()
    }
}

/// Why a message was taken for a replay.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Replay {
    /// It comes from an earlier life of its sender.
    OldLife,
    /// Its number was seen already, or is too far behind the newest.
    Seen,
}

/// Each sender's newest life and the numbers seen near its newest message.
#[derive(Debug, Default)]
pub struct ReplayGuard {
    senders: BTreeMap<String, Window>,
}

#[derive(Debug)]
struct Window {
    life: u64,
    top: u64,
    /// Bit k: number `top - k` was seen.
    seen: Vec<u64>,
}

impl Window {
    fn new(life: u64, seq: u64) -> Window {
        let mut w = Window { life, top: seq, seen: vec![0; (REPLAY_WINDOW / 64) as usize] };
        w.set(0);
        w
    }
    fn bit(&self, k: u64) -> bool {
        self.seen[(k / 64) as usize] >> (k % 64) & 1 == 1
    }
    fn set(&mut self, k: u64) {
        self.seen[(k / 64) as usize] |= 1 << (k % 64);
    }
    fn shift(&mut self, by: u64) {
        if by >= REPLAY_WINDOW {
            self.seen.iter_mut().for_each(|w| *w = 0);
            return;
        }
        for k in (0..REPLAY_WINDOW).rev() {
            let was = k >= by && self.bit(k - by);
            let word = &mut self.seen[(k / 64) as usize];
            if was {
                *word |= 1 << (k % 64);
            } else {
                *word &= !(1 << (k % 64));
            }
        }
    }
}

impl ReplayGuard {
    /// Takes message `seq` of `sender`'s life `life`, or says why it is a replay. A later life
    /// (the sender restarted) starts afresh.
    pub fn admit(&mut self, sender: &str, life: u64, seq: u64) -> Result<(), Replay> {
        let Some(w) = self.senders.get_mut(sender) else {
            self.senders.insert(sender.to_string(), Window::new(life, seq));
            return Ok(());
        };
        if life < w.life {
            return Err(Replay::OldLife);
        }
        if life > w.life {
            *w = Window::new(life, seq);
            return Ok(());
        }
        if seq > w.top {
            w.shift(seq - w.top);
            w.top = seq;
            w.set(0);
            return Ok(());
        }
        let back = w.top - seq;
        if back >= REPLAY_WINDOW || w.bit(back) {
            return Err(Replay::Seen);
        }
        w.set(back);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn a_tag_holds_only_for_its_body_key_expression_and_key() {
        let k = MissionKey::new("sixteen chars ok").unwrap();
        let t = k.tag("armada/m/cfp", b"body");
        assert!(k.verify("armada/m/cfp", b"body", &t));
        assert!(!k.verify("armada/m/cfp", b"bodz", &t));
        assert!(!k.verify("armada/m/robot/a/inbox", b"body", &t), "moved to another key");
        let other = MissionKey::new("another key, long").unwrap();
        assert!(!other.verify("armada/m/cfp", b"body", &t));
        assert!(MissionKey::new("short").is_err());
        assert_eq!(format!("{k:?}"), "MissionKey(..)", "never printed");
    }

    #[test]
    fn the_guard_takes_each_number_once_in_any_order_and_no_earlier_life() {
        let mut g = ReplayGuard::default();
        assert_eq!(g.admit("a", 5, 10), Ok(()));
        assert_eq!(g.admit("a", 5, 10), Err(Replay::Seen));
        assert_eq!(g.admit("a", 5, 12), Ok(()));
        assert_eq!(g.admit("a", 5, 11), Ok(()), "late but inside the window");
        assert_eq!(g.admit("a", 5, 11), Err(Replay::Seen));
        assert_eq!(g.admit("a", 5, 12 + REPLAY_WINDOW), Ok(()));
        assert_eq!(g.admit("a", 5, 12), Err(Replay::Seen), "fallen out of the window");
        assert_eq!(g.admit("a", 4, 999_999), Err(Replay::OldLife));
        assert_eq!(g.admit("a", 6, 1), Ok(()), "a restart starts afresh");
        assert_eq!(g.admit("b", 1, 1), Ok(()), "senders apart");
    }
}
