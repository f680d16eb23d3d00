//! The message encodings: both round-trip every sound message, and the binary decoder takes
//! only what the encoder writes, with errors that say where.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

use armada_cnp::codec::{self, VERSION};
use armada_cnp::{
    AgentId, Bid, BidTerms, Body, Constraint, ConstraintSet, ConversationId, DecodeError, Environment,
    FailureContent, Instant, Message, MessageId, Receivers, Refusal, RejectReason, Report, Requirements,
    SensorSet, Sighting, TaskId, TaskSpec, Terms,
};
use proptest::prelude::*;
use std::sync::Arc;

fn finite() -> impl Strategy<Value = f64> {
    prop_oneof![-1e6..1e6f64, Just(0.0), Just(1.0), Just(-0.0), Just(f64::MAX), Just(f64::MIN_POSITIVE)]
}

fn non_negative() -> impl Strategy<Value = f64> {
    prop_oneof![0.0..1e6f64, Just(0.0), Just(f64::MAX)]
}

fn requirements() -> impl Strategy<Value = Requirements> {
    (
        proptest::option::of(0usize..4),
        any::<bool>(),
        0u16..(1 << 9),
        proptest::option::of((0.0..1e5f64, 0.0..1e5f64)),
        proptest::option::of(non_negative()),
        proptest::option::of(non_negative()),
    )
        .prop_map(|(env, stealthy, sensors, window, min_speed, min_range)| Requirements {
            environment: env.map(|e| Environment::ALL[e]),
            stealthy,
            sensors: SensorSet::from_bits(sensors).unwrap_or_default(),
            window: window.map(|(a, b)| [a.min(b), a.max(b)]),
            min_speed,
            min_range,
        })
}

fn task() -> impl Strategy<Value = TaskSpec> {
    (
        any::<u32>(),
        "\\PC{0,12}",
        proptest::option::of((finite(), finite())),
        proptest::option::of((finite(), finite())),
        requirements(),
        proptest::collection::btree_set(any::<u32>(), 0..5),
    )
        .prop_map(|(id, name, location, velocity, requirements, excluded)| TaskSpec {
            id: TaskId(id),
            name,
            location: location.map(|(x, y)| [x, y]),
            velocity: velocity.map(|(x, y)| [x, y]),
            requirements,
            excluded: excluded.into_iter().map(AgentId).collect(),
        })
}

fn bid() -> impl Strategy<Value = Bid> {
    let value = prop_oneof![Just(1.0), Just(f64::MIN_POSITIVE), 1e-9..=1.0f64];
    let terms = prop_oneof![
        Just(Terms::External),
        (finite(), finite(), any::<bool>(), finite(), finite(), finite()).prop_map(
            |(distance, time, intercept, fuel_on_arrival, time_score, time_weight)| {
                Terms::Computed(BidTerms {
                    distance,
                    time,
                    intercept,
                    fuel_on_arrival,
                    time_score,
                    time_weight,
                })
            }
        ),
    ];
    (value, terms).prop_map(|(value, terms)| Bid { value, terms })
}

fn body() -> impl Strategy<Value = Body> {
    prop_oneof![
        task().prop_map(|t| Body::Cfp(Arc::new(t))),
        bid().prop_map(Body::Propose),
        (1u32..(1 << 19)).prop_map(|b| Body::Refuse(Refusal { unmet: ConstraintSet::from_bits(b).unwrap() })),
        task().prop_map(|t| Body::AcceptProposal(Arc::new(t))),
        (0usize..5).prop_map(|r| Body::RejectProposal(
            [
                RejectReason::Outbid,
                RejectReason::Late,
                RejectReason::NotAddressed,
                RejectReason::Revised,
                RejectReason::Closed
            ][r]
        )),
        Just(Body::Inform(Report::Done)),
        Just(Body::Inform(Report::Progress)),
        "\\PC{0,20}".prop_map(|s| Body::Inform(Report::Result(s))),
        bid().prop_map(|b| Body::Inform(Report::Challenge(b))),
        (requirements(), "\\PC{0,20}", proptest::option::of((finite(), finite(), finite(), finite())))
            .prop_map(|(needs, reason, seen)| {
                let target = seen.map(|(x, y, vx, vy)| Sighting { location: [x, y], velocity: [vx, vy] });
                Body::Failure(Box::new(FailureContent::Renege { needs, reason, target }))
            }),
        "\\PC{0,20}".prop_map(|reason| Body::Failure(Box::new(FailureContent::Yielded { reason }))),
        Just(Body::Failure(Box::new(FailureContent::Lapsed))),
        Just(Body::Cancel),
        "\\PC{0,20}".prop_map(Body::NotUnderstood),
    ]
}

fn message() -> impl Strategy<Value = Message> {
    (
        any::<u32>(),
        proptest::collection::vec(any::<u32>(), 1..6),
        (any::<u32>(), any::<u32>(), any::<u32>()),
        proptest::option::of(1..=u64::MAX),
        proptest::option::of(1..=u64::MAX),
        proptest::option::of(any::<u64>()),
        body(),
    )
        .prop_map(|(sender, receivers, (i, t, r), rw, irt, rb, body)| Message {
            sender: AgentId(sender),
            receivers: Receivers::of(receivers.into_iter().map(AgentId).collect()),
            conversation: ConversationId { initiator: AgentId(i), task: TaskId(t), round: r },
            reply_with: rw.and_then(MessageId::new),
            in_reply_to: irt.and_then(MessageId::new),
            reply_by: rb.map(Instant),
            body,
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn every_sound_message_round_trips_through_both_forms(m in message()) {
        prop_assert!(m.is_sound());
        let bytes = codec::encode(&m);
        let back = codec::decode(&bytes);
        prop_assert_eq!(back.as_ref(), Ok(&m));
        prop_assert_eq!(codec::encode(&back.unwrap()), bytes);
        let json = codec::to_json(&m);
        prop_assert_eq!(codec::from_json(&json), Ok(m));
    }

    #[test]
    fn every_truncation_and_extension_is_an_error(m in message(), cut in any::<prop::sample::Index>()) {
        let bytes = codec::encode(&m);
        let k = cut.index(bytes.len());
        prop_assert!(codec::decode(&bytes[..k]).is_err());
        let mut longer = bytes.clone();
        longer.push(0);
        prop_assert_eq!(codec::decode(&longer), Err(DecodeError::Trailing { at: bytes.len(), count: 1 }));
    }

    #[test]
    fn decoding_any_bytes_never_panics_and_what_decodes_reencodes_to_itself(bytes in proptest::collection::vec(any::<u8>(), 0..80)) {
        if let Ok(m) = codec::decode(&bytes) {
            prop_assert_eq!(codec::encode(&m), bytes);
        }
    }
}

fn propose(value: f64) -> Message {
    Message {
        sender: AgentId(3),
        receivers: Receivers::One(AgentId(9)),
        conversation: ConversationId { initiator: AgentId(9), task: TaskId(2), round: 0 },
        reply_with: MessageId::new(1),
        in_reply_to: None,
        reply_by: Some(Instant(4000)),
        body: Body::Propose(Bid { value, terms: Terms::External }),
    }
}

#[test]
fn the_binary_form_is_compact() {
    let bytes = codec::encode(&propose(0.5));
    // version, performative, sender, 1 receiver, conversation (3), flags, reply-with,
    // reply-by (2 bytes), bid (8), terms kind.
    assert_eq!(bytes.len(), 21, "{bytes:?}");
    assert_eq!(bytes[0], VERSION);
}

#[test]
fn decode_errors_say_where_and_what() {
    let mut bytes = codec::encode(&propose(0.5));
    bytes[0] = 1;
    assert_eq!(
        codec::decode(&bytes).unwrap_err().to_string(),
        "this armada reads CNP messages of version 2, found version 1"
    );
    let mut bytes = codec::encode(&propose(0.5));
    bytes[1] = 9;
    assert_eq!(
        codec::decode(&bytes).unwrap_err().to_string(),
        "byte 1: expected a performative code from 0 to 8, found 9"
    );
    // A bid out of (0, 1] is refused at its byte.
    let mut bytes = codec::encode(&propose(0.5));
    let at = bytes.len() - 9;
    bytes[at..at + 8].copy_from_slice(&1.5f64.to_le_bytes());
    assert_eq!(
        codec::decode(&bytes).unwrap_err().to_string(),
        format!("byte {at}: expected a bid in (0, 1], found 1.5")
    );
    assert_eq!(codec::decode(&[]).unwrap_err(), DecodeError::Empty);
    assert_eq!(
        codec::decode(&[2, 0, 0x80]).unwrap_err().to_string(),
        "byte 3: expected the sender, found the end of the message"
    );
    assert_eq!(
        codec::decode(&[2, 0, 0x80, 0x00]).unwrap_err().to_string(),
        "byte 2: expected the sender, found a number not in its shortest form"
    );
}

#[test]
fn json_is_versioned_and_checked() {
    let json = codec::to_json(&propose(0.5));
    assert_eq!(
        json,
        r#"{"version":2,"sender":3,"receivers":[9],"conversation":{"initiator":9,"task":2,"round":0},"reply_with":1,"reply_by":4000,"body":{"performative":"propose","content":{"value":0.5,"terms":"external"}}}"#
    );
    let newer = json.replace("\"version\":2", "\"version\":7");
    assert_eq!(codec::from_json(&newer), Err(DecodeError::Version { found: 7 }));
    let unsound = json.replace("0.5", "2.5");
    assert!(codec::from_json(&unsound).unwrap_err().to_string().contains("a bid in (0, 1]"));
    let refusal = Message { body: Body::Refuse(Refusal::because(Constraint::Environment)), ..propose(0.5) };
    assert_eq!(codec::from_json(&codec::to_json(&refusal)), Ok(refusal));
    assert!(codec::from_json("{\"version\":1").unwrap_err().to_string().starts_with("1:"));
}
