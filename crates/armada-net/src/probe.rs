//! The raw zenoh peers a benchmark measures armada's networked auction against: a queryable
//! that answers every query at once in zenoh's own thread (echoing the payload, or one byte),
//! a request/reply round trip to one such process, and a fan-out to many. No armada envelope,
//! no key, no Contract Net: the cost of zenoh alone, so that what armada adds shows.

use crate::bus::Bus;
use crate::error::NetError;
use std::time::{Duration, Instant};
use zenoh::Wait;

/// A queryable that answers as long as it is kept.
pub struct Answerer {
    _queryable: zenoh::query::Queryable<()>,
}

/// Answers every query on `key` at once: with the query's own payload when `echo`, else with
/// one byte.
pub fn answer(bus: &Bus, key: &str, echo: bool) -> Result<Answerer, NetError> {
    let queryable = bus
        .session()
        .declare_queryable(key.to_string())
        .callback(move |q| {
            let payload = if echo {
                q.payload().map(|p| p.to_bytes().into_owned()).unwrap_or_default()
            } else {
                vec![1u8]
            };
            // A reply that cannot be sent means the asker has gone: nothing to do about it here.
            let _ = q.reply(q.key_expr().clone(), payload).wait();
        })
        .wait()
        .map_err(|e| NetError::Zenoh(format!("cannot answer on {key}: {e}")))?;
    Ok(Answerer { _queryable: queryable })
}

/// One query to `key` and its first reply: the time it took, or none when no one answered
/// (the answerer's declaration has not reached this process yet).
pub fn round_trip(bus: &Bus, key: &str, payload: &[u8]) -> Result<Option<Duration>, NetError> {
    let t = Instant::now();
    let replies = bus
        .session()
        .get(key.to_string())
        .payload(payload.to_vec())
        .wait()
        .map_err(|e| NetError::Zenoh(format!("cannot query {key}: {e}")))?;
    match replies.recv() {
        Ok(reply) if reply.result().is_ok() => Ok(Some(t.elapsed())),
        _ => Ok(None),
    }
}

/// One query to `key` that every answerer receives: the time until `n` have replied, or none
/// when fewer did within `timeout`.
pub fn fan_out(bus: &Bus, key: &str, n: usize, timeout: Duration) -> Result<Option<Duration>, NetError> {
    let t = Instant::now();
    let replies = bus
        .session()
        .get(key.to_string())
        .target(zenoh::query::QueryTarget::All)
        .consolidation(zenoh::query::ConsolidationMode::None)
        .timeout(timeout)
        .wait()
        .map_err(|e| NetError::Zenoh(format!("cannot query {key}: {e}")))?;
    let mut got = 0;
    while got < n {
        match replies.recv() {
            Ok(r) if r.result().is_ok() => got += 1,
            Ok(_) => {}
            Err(_) => break,
        }
    }
    Ok((got >= n).then(|| t.elapsed()))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::{Log, NetConfig, Part};

    /// A bus on loopback: the first listens on `port`, the others connect to it.
    fn bus(me: &str, port: u16) -> Bus {
        let mut c = NetConfig::defaults(if me == "world" { Part::World } else { Part::Robot });
        c.mission = "probetest".into();
        if me == "world" {
            c.listen = vec![format!("tcp/127.0.0.1:{port}")];
        } else {
            c.connect = vec![format!("tcp/127.0.0.1:{port}")];
        }
        Bus::open(&c, me, Log::quiet(me)).unwrap()
    }

    /// Tries `f` until it gives a time (the peers' declarations take a moment to spread).
    fn eventually(mut f: impl FnMut() -> Option<Duration>) -> Duration {
        let until = Instant::now() + Duration::from_secs(30);
        loop {
            if let Some(d) = f() {
                return d;
            }
            assert!(Instant::now() < until, "no answer in 30 s");
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    #[test]
    fn a_round_trip_is_answered_by_one_peer_and_a_fan_out_waits_for_every_answerer() {
        let port = std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
        let world = bus("world", port);
        let (one, two) = (bus("one", port), bus("two", port));
        let _echo = answer(&world, "armada/probetest/echo", true).unwrap();
        let _answerers = [
            answer(&world, "armada/probetest/fan", false).unwrap(),
            answer(&one, "armada/probetest/fan", false).unwrap(),
        ];
        eventually(|| round_trip(&two, "armada/probetest/echo", b"ping").unwrap());
        eventually(|| fan_out(&two, "armada/probetest/fan", 2, Duration::from_secs(2)).unwrap());
        assert_eq!(
            fan_out(&two, "armada/probetest/fan", 3, Duration::from_millis(300)).unwrap(),
            None,
            "two answerers never make three"
        );
        for b in [two, one, world] {
            b.close();
        }
    }
}
