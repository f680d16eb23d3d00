//! The Contract Net's protocol paths, one test each, run through the multi-party harness in
//! virtual time (and, for the messages a machine must answer itself, by driving one machine).

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

use armada_cnp::harness::{Action, DurationRange, LinkConfig, Sim, Trace, WorkModel};
use armada_cnp::initiator::{Answer, RoundEnd};
use armada_cnp::{
    AgentId, Bid, Body, Constraint, ConversationId, Duration, Environment, Failure, FailureContent,
    Initiator, InitiatorConfig, InitiatorEvent, Instant, LostReason, Message, Outcome, Participant,
    ParticipantConfig, ParticipantEvent, Receivers, RejectReason, Report, Requirements, RobotProfile,
    SensorSet, TableBidder, TaskId, TaskSpec,
};
use armada_mission::{Robot, Sensor, VehicleType};

const LEADER: AgentId = AgentId(1000);
const T: TaskId = TaskId(7);

fn config() -> InitiatorConfig {
    InitiatorConfig::default()
}

/// A harness with robots bidding these values for task 7, contractors driven by the test.
fn table_sim(seed: u64, bids: &[f64]) -> Sim<TableBidder> {
    let mut sim = Sim::new(seed, LEADER, LinkConfig::default());
    sim.work = None;
    for b in bids {
        let mut table = vec![0.0; 8];
        table[7] = *b;
        sim.add_robot(TableBidder { bids: table }, ParticipantConfig::default());
    }
    sim
}

fn initiator_events<B: armada_cnp::Bidder + Clone>(sim: &Sim<B>) -> Vec<(Instant, InitiatorEvent)> {
    sim.trace
        .iter()
        .filter_map(|t| match t {
            Trace::Initiator { at, event, .. } => Some((*at, event.clone())),
            _ => None,
        })
        .collect()
}

fn participant_events<B: armada_cnp::Bidder + Clone>(
    sim: &Sim<B>,
    agent: AgentId,
) -> Vec<(Instant, ParticipantEvent)> {
    sim.trace
        .iter()
        .filter_map(|t| match t {
            Trace::Participant { at, agent: a, event } if *a == agent => Some((*at, event.clone())),
            _ => None,
        })
        .collect()
}

fn sent<B: armada_cnp::Bidder + Clone>(sim: &Sim<B>, from: AgentId) -> Vec<(Instant, Message)> {
    sim.trace
        .iter()
        .filter_map(|t| match t {
            Trace::Sent { at, msg, .. } if msg.sender == from => Some((*at, msg.clone())),
            _ => None,
        })
        .collect()
}

fn awards<B: armada_cnp::Bidder + Clone>(sim: &Sim<B>) -> Vec<(u32, AgentId)> {
    initiator_events(sim)
        .into_iter()
        .filter_map(|(_, e)| match e {
            InitiatorEvent::Awarded { round, contractor, .. } => Some((round, contractor)),
            _ => None,
        })
        .collect()
}

fn conversation(round: u32) -> ConversationId {
    ConversationId { initiator: LEADER, task: T, round }
}

/// Runs until a robot holds task 7 (the award has reached it).
fn run_until_awarded<B: armada_cnp::Bidder + Clone>(sim: &mut Sim<B>) -> AgentId {
    for _ in 0..10_000 {
        if let Some(c) = sim.contractors(T).first() {
            return *c;
        }
        assert!(sim.step(), "the harness ran dry before an award");
    }
    panic!("no award");
}

fn complete(sim: &mut Sim<TableBidder>, agent: AgentId, round: u32, report: Report) {
    sim.act(agent, |p, now| p.complete(now, conversation(round), report)).expect("alive").expect("holds it");
}

#[test]
fn the_cfp_carries_reply_by_and_a_proposal_after_it_is_rejected_as_late() {
    let mut sim = table_sim(1, &[0.5, 0.6, 0.9]);
    sim.set_link(
        AgentId(2),
        LEADER,
        LinkConfig { latency: DurationRange::new(Duration(3000), Duration(3000)), ..Default::default() },
    );
    sim.add_task(TaskSpec::new(T, "InspectTask"), config(), Instant(100));
    sim.run(Instant(20_000));
    let (at, cfp) = sent(&sim, LEADER).into_iter().find(|(_, m)| matches!(m.body, Body::Cfp(_))).unwrap();
    assert_eq!(at, Instant(100));
    assert_eq!(cfp.reply_by, Some(Instant(2100)), "reply-by = sent + the 2 s bid window");
    assert_eq!(awards(&sim), vec![(0, AgentId(1))], "the best bid in time wins, not the late 0.9");
    let late = sent(&sim, LEADER)
        .into_iter()
        .find(|(_, m)| m.receivers == Receivers::One(AgentId(2)))
        .map(|(_, m)| m.body)
        .unwrap();
    assert_eq!(late, Body::RejectProposal(RejectReason::Late));
    let lost = participant_events(&sim, AgentId(2));
    assert_eq!(
        lost.last().unwrap().1,
        ParticipantEvent::Lost {
            conversation: conversation(0),
            reason: LostReason::Rejected(RejectReason::Late)
        }
    );
    assert!(sim.violations.is_empty(), "{:?}", sim.violations);
}

#[test]
fn silence_counts_as_refusal_and_the_round_closes_at_its_reply_by() {
    let mut sim = table_sim(2, &[0.5, 0.6, 0.9]);
    sim.schedule(Instant(0), Action::Crash(AgentId(2)));
    sim.add_task(TaskSpec::new(T, "InspectTask"), config(), Instant(100));
    let winner = run_until_awarded(&mut sim);
    assert_eq!(winner, AgentId(1), "the silent 0.9 counts as a refusal");
    let (at, _) = initiator_events(&sim)
        .into_iter()
        .find(|(_, e)| matches!(e, InitiatorEvent::Awarded { .. }))
        .unwrap();
    assert_eq!(at, Instant(2101), "it waited for the silent robot until just past the reply-by");
}

#[test]
fn the_auction_closes_early_once_every_addressed_participant_has_answered() {
    let mut sim = table_sim(3, &[0.5, 0.0, 0.9]);
    sim.add_task(TaskSpec::new(T, "InspectTask"), config(), Instant(100));
    assert_eq!(run_until_awarded(&mut sim), AgentId(2));
    let (at, _) = initiator_events(&sim)
        .into_iter()
        .find(|(_, e)| matches!(e, InitiatorEvent::Awarded { .. }))
        .unwrap();
    assert!(at < Instant(300), "awarded at {at}, as soon as the last answer (a refusal) came");
}

#[test]
fn the_highest_bid_wins_and_the_losers_get_reject_proposal() {
    let mut sim = table_sim(4, &[0.3, 0.8, 0.5]);
    sim.add_task(TaskSpec::new(T, "InspectTask"), config(), Instant(0));
    assert_eq!(run_until_awarded(&mut sim), AgentId(1));
    sim.run_until(Instant(1000));
    let rejects: Vec<Message> = sent(&sim, LEADER)
        .into_iter()
        .map(|(_, m)| m)
        .filter(|m| matches!(m.body, Body::RejectProposal(_)))
        .collect();
    assert_eq!(rejects.len(), 1, "one reject-proposal message to all the losers");
    assert_eq!(rejects[0].receivers.as_slice(), &[AgentId(0), AgentId(2)]);
    assert_eq!(rejects[0].body, Body::RejectProposal(RejectReason::Outbid));
    for loser in [AgentId(0), AgentId(2)] {
        assert_eq!(
            participant_events(&sim, loser),
            vec![(
                participant_events(&sim, loser)[0].0,
                ParticipantEvent::Lost {
                    conversation: conversation(0),
                    reason: LostReason::Rejected(RejectReason::Outbid)
                }
            )]
        );
    }
    let accept =
        sent(&sim, LEADER).into_iter().find(|(_, m)| matches!(m.body, Body::AcceptProposal(_))).unwrap().1;
    assert_eq!(accept.receivers, Receivers::One(AgentId(1)));
    assert!(accept.in_reply_to.is_some(), "the award quotes the proposal's reply-with");
}

#[test]
fn ties_go_to_the_lower_robot_id() {
    let mut sim = table_sim(5, &[0.7, 0.7, 0.7]);
    sim.add_task(TaskSpec::new(T, "InspectTask"), config(), Instant(0));
    assert_eq!(run_until_awarded(&mut sim), AgentId(0));
    let mut sim = table_sim(6, &[0.5, 0.7, 0.7]);
    sim.add_task(TaskSpec::new(T, "InspectTask"), config(), Instant(0));
    assert_eq!(run_until_awarded(&mut sim), AgentId(1));
}

#[test]
fn a_proposal_neither_accepted_nor_rejected_by_its_reply_by_counts_as_rejected() {
    let mut sim = table_sim(7, &[0.9, 0.6]);
    // Nothing from the leader reaches robot 0 after its CFP: neither award nor rejection.
    sim.add_task(TaskSpec::new(T, "InspectTask"), config(), Instant(0));
    sim.run_until(Instant(60));
    sim.set_link(LEADER, AgentId(0), LinkConfig { loss: 1.0, ..Default::default() });
    sim.work = Some(WorkModel::default());
    assert!(sim.run(Instant(120_000)));
    let events = participant_events(&sim, AgentId(0));
    assert_eq!(
        events[0].1,
        ParticipantEvent::Lost { conversation: conversation(0), reason: LostReason::Lapsed }
    );
    assert!(events[0].0 > Instant(4000), "lapsed only after its own reply-by (CFP's + 2 s grace)");
    assert!(!events.iter().any(|(_, e)| matches!(e, ParticipantEvent::Awarded { .. })));
    // The initiator presumed the silent contractor lost, excluded it and re-auctioned.
    let reauction = initiator_events(&sim).into_iter().find_map(|(_, e)| match e {
        InitiatorEvent::Reauction { after, .. } => Some(after),
        _ => None,
    });
    assert_eq!(reauction, Some(RoundEnd::Lost { contractor: AgentId(0) }));
    assert_eq!(awards(&sim), vec![(0, AgentId(0)), (1, AgentId(1))]);
    assert!(matches!(
        sim.initiator(T).unwrap().outcome(),
        Some(Outcome::Done { contractor: AgentId(1), .. })
    ));
    assert!(sim.violations.is_empty(), "{:?}", sim.violations);
}

#[test]
fn the_award_binds_until_the_contractor_informs_done() {
    let mut sim = table_sim(8, &[0.2, 0.9]);
    sim.add_task(TaskSpec::new(T, "InspectTask"), config(), Instant(0));
    let winner = run_until_awarded(&mut sim);
    sim.run_until(Instant(9000));
    assert_eq!(sim.initiator(T).unwrap().contractor(), Some(winner), "still bound");
    complete(&mut sim, winner, 0, Report::Done);
    sim.run(Instant(60_000));
    assert_eq!(
        sim.initiator(T).unwrap().outcome(),
        Some(&Outcome::Done { contractor: winner, report: Report::Done, round: 0 })
    );
}

#[test]
fn a_contractor_can_end_the_award_with_a_result() {
    let mut sim = table_sim(9, &[0.9]);
    sim.add_task(TaskSpec::new(T, "TrackTask"), config(), Instant(0));
    let winner = run_until_awarded(&mut sim);
    complete(&mut sim, winner, 0, Report::Result("target at 410,254".into()));
    sim.run(Instant(60_000));
    assert_eq!(
        sim.initiator(T).unwrap().outcome(),
        Some(&Outcome::Done {
            contractor: winner,
            report: Report::Result("target at 410,254".into()),
            round: 0
        })
    );
}

#[test]
fn progress_reports_renew_the_award_past_its_first_deadline() {
    let mut sim = table_sim(10, &[0.9]);
    sim.add_task(TaskSpec::new(T, "TrackTask"), config(), Instant(0));
    let winner = run_until_awarded(&mut sim);
    // Three progress deadlines (10 s each) pass while the contractor works.
    sim.run_until(Instant(35_000));
    assert_eq!(sim.initiator(T).unwrap().contractor(), Some(winner));
    assert_eq!(sim.contractors(T), vec![winner]);
    let reports = sent(&sim, winner).iter().filter(|(_, m)| m.body == Body::Inform(Report::Progress)).count();
    assert!(reports >= 15, "a report every 2 s: {reports}");
    let renewals =
        sent(&sim, LEADER).iter().filter(|(_, m)| matches!(m.body, Body::AcceptProposal(_))).count();
    assert_eq!(renewals, reports + 1, "the award, then one renewal per report");
    complete(&mut sim, winner, 0, Report::Done);
    sim.run(Instant(60_000));
    assert!(matches!(sim.initiator(T).unwrap().outcome(), Some(Outcome::Done { .. })));
}

#[test]
fn the_initiator_can_cancel_an_award() {
    let mut sim = table_sim(11, &[0.9, 0.1]);
    sim.add_task(TaskSpec::new(T, "TrackTask"), config(), Instant(0));
    let winner = run_until_awarded(&mut sim);
    let now = sim.now();
    sim.schedule(now + Duration(500), Action::CancelTask(T));
    sim.run(Instant(60_000));
    assert_eq!(sim.initiator(T).unwrap().outcome(), Some(&Outcome::Failed(Failure::Cancelled { round: 0 })));
    assert_eq!(
        participant_events(&sim, winner).last().unwrap().1,
        ParticipantEvent::Cancelled { conversation: conversation(0) }
    );
    assert!(sim.contractors(T).is_empty());
}

#[test]
fn a_contractor_can_cancel_and_the_task_is_reauctioned_without_it() {
    let mut sim = table_sim(12, &[0.9, 0.4]);
    sim.add_task(TaskSpec::new(T, "TrackTask"), config(), Instant(0));
    let winner = run_until_awarded(&mut sim);
    assert_eq!(winner, AgentId(0));
    sim.act(winner, |p, now| p.cancel(now, conversation(0))).unwrap().unwrap();
    sim.work = Some(WorkModel::default());
    sim.run(Instant(60_000));
    assert_eq!(awards(&sim), vec![(0, AgentId(0)), (1, AgentId(1))]);
    assert_eq!(sim.initiator(T).unwrap().task().excluded, vec![AgentId(0)]);
    assert!(matches!(
        sim.initiator(T).unwrap().outcome(),
        Some(Outcome::Done { contractor: AgentId(1), .. })
    ));
}

fn robot(id: &str, vehicle: VehicleType, at: [f64; 2], sensors: &[Sensor]) -> RobotProfile {
    RobotProfile::of(&Robot { sensors: sensors.to_vec(), ..Robot::new(id, vehicle, at) })
}

#[test]
fn a_renege_reauctions_with_its_constraints_and_without_the_reneger() {
    let mut sim: Sim<RobotProfile> = Sim::new(13, LEADER, LinkConfig::default());
    sim.work = None;
    sim.add_robot(robot("uav1", VehicleType::Uav, [0.0, 0.0], &[]), ParticipantConfig::default());
    sim.add_robot(
        robot("usv1", VehicleType::Usv, [500.0, 0.0], &[Sensor::Sonar]),
        ParticipantConfig::default(),
    );
    sim.add_robot(robot("usv2", VehicleType::Usv, [400.0, 0.0], &[]), ParticipantConfig::default());
    let task = TaskSpec::new(T, "MineOceanTask")
        .at([10.0, 0.0])
        .requiring(Requirements { environment: Some(Environment::Surface), ..Default::default() });
    sim.add_task(task, config(), Instant(0));
    assert_eq!(run_until_awarded(&mut sim), AgentId(0), "the nearest robot wins first");
    let needs = Requirements { sensors: SensorSet::of(&[Sensor::Sonar]), ..Default::default() };
    sim.act(AgentId(0), |p, now| p.renege(now, conversation(0), needs, "the mine is submerged: needs sonar"))
        .unwrap()
        .unwrap();
    assert_eq!(run_until_awarded(&mut sim), AgentId(1), "the only robot with sonar, though farther");
    let cfp = sent(&sim, LEADER)
        .into_iter()
        .map(|(_, m)| m)
        .filter(|m| matches!(m.body, Body::Cfp(_)))
        .nth(1)
        .unwrap();
    assert_eq!(cfp.receivers.as_slice(), &[AgentId(1), AgentId(2)], "the reneger is not asked");
    let Body::Cfp(spec) = &cfp.body else { unreachable!() };
    assert_eq!(spec.excluded, vec![AgentId(0)]);
    assert!(spec.requirements.sensors.contains(Sensor::Sonar));
    assert_eq!(spec.requirements.environment, Some(Environment::Surface));
    let refusal = sent(&sim, AgentId(2)).into_iter().find_map(|(_, m)| match m.body {
        Body::Refuse(r) => Some(r),
        _ => None,
    });
    assert!(refusal.unwrap().unmet.contains(Constraint::Sensor(Sensor::Sonar)));
    let reauction = initiator_events(&sim).into_iter().find_map(|(_, e)| match e {
        InitiatorEvent::Reauction { after, round } => Some((round, after)),
        _ => None,
    });
    assert_eq!(
        reauction,
        Some((
            1,
            RoundEnd::Reneged {
                contractor: AgentId(0),
                needs,
                reason: "the mine is submerged: needs sonar".into()
            }
        ))
    );
}

#[test]
fn a_contractor_silent_past_its_progress_deadline_is_presumed_lost_and_its_task_reauctioned() {
    let mut sim = table_sim(14, &[0.9, 0.5]);
    sim.add_task(TaskSpec::new(T, "TrackTask"), config(), Instant(0));
    let winner = run_until_awarded(&mut sim);
    let now = sim.now();
    sim.partition(&[winner], &[LEADER], now + Duration(100), Instant(1_000_000));
    sim.work = Some(WorkModel {
        duration: DurationRange::new(Duration(60_000), Duration(60_000)),
        ..Default::default()
    });
    assert!(sim.run(Instant(400_000)));
    let lost_at = initiator_events(&sim)
        .into_iter()
        .find_map(|(at, e)| {
            matches!(e, InitiatorEvent::Reauction { after: RoundEnd::Lost { .. }, .. }).then_some(at)
        })
        .expect("presumed lost");
    let expired_at = participant_events(&sim, winner)
        .into_iter()
        .find_map(|(at, e)| matches!(e, ParticipantEvent::Expired { .. }).then_some(at))
        .expect("the cut-off contractor's award expired");
    assert!(expired_at <= lost_at, "the old contractor stops no later than the re-auction");
    assert_eq!(awards(&sim)[1], (1, AgentId(1)));
    assert!(sim.violations.is_empty(), "never two contractors: {:?}", sim.violations);
}

#[test]
fn a_task_no_robot_will_take_fails_naming_the_constraints_no_one_met() {
    let mut sim: Sim<RobotProfile> = Sim::new(15, LEADER, LinkConfig::default());
    sim.add_robot(robot("usv1", VehicleType::Usv, [0.0, 0.0], &[Sensor::EoIr]), ParticipantConfig::default());
    sim.add_robot(robot("uuv1", VehicleType::Uuv, [0.0, 0.0], &[]), ParticipantConfig::default());
    let task = TaskSpec::new(T, "SearchUAVTask").at([100.0, 100.0]).requiring(Requirements {
        environment: Some(Environment::Air),
        sensors: SensorSet::of(&[Sensor::EoIr]),
        ..Default::default()
    });
    sim.add_task(task, config(), Instant(0));
    assert!(sim.run(Instant(60_000)));
    let Some(Outcome::Failed(Failure::NoBids { answers, .. })) = sim.initiator(T).unwrap().outcome() else {
        panic!("{:?}", sim.initiator(T).unwrap().outcome())
    };
    let sets: Vec<_> = answers
        .iter()
        .map(|(_, a)| match a {
            Answer::Refused(r) => r.unmet,
            other => panic!("{other:?}"),
        })
        .collect();
    let common = sets.iter().fold(sets[0], |acc, s| acc.intersection(*s));
    assert_eq!(common.iter().collect::<Vec<_>>(), vec![Constraint::Environment], "no robot is a UAV");
    assert!(sets[1].contains(Constraint::Sensor(Sensor::EoIr)), "the UUV also lacks EO_IR");
}

#[test]
fn a_round_nobody_answers_is_retried_and_a_restarted_robot_can_win_it() {
    let mut sim = table_sim(16, &[0.9]);
    sim.schedule(Instant(0), Action::Crash(AgentId(0)));
    sim.schedule(Instant(1000), Action::Restart(AgentId(0)));
    sim.add_task(TaskSpec::new(T, "TrackTask"), config(), Instant(100));
    assert_eq!(run_until_awarded(&mut sim), AgentId(0));
    let events = initiator_events(&sim);
    assert_eq!(
        events[0].1,
        InitiatorEvent::Reauction { round: 1, after: RoundEnd::Unanswered { silent: vec![AgentId(0)] } }
    );
    assert_eq!(awards(&sim), vec![(1, AgentId(0))]);

    // If it never comes back, the task fails once the rounds run out, every answer silent.
    let mut sim = table_sim(17, &[0.9]);
    sim.schedule(Instant(0), Action::Crash(AgentId(0)));
    sim.add_task(TaskSpec::new(T, "TrackTask"), config(), Instant(0));
    assert!(sim.run(Instant(60_000)));
    assert_eq!(
        sim.initiator(T).unwrap().outcome(),
        Some(&Outcome::Failed(Failure::NoBids {
            round: 4,
            answers: vec![(AgentId(0), Answer::Silent)],
            requirements: Requirements::default()
        }))
    );
}

#[test]
fn iterated_contract_net_sends_a_revised_cfp_to_a_subset_of_the_bidders() {
    let mut sim = table_sim(18, &[0.9, 0.6, 0.5, 0.0]);
    let held = InitiatorConfig { hold_award: true, ..config() };
    sim.add_task(TaskSpec::new(T, "TrackTask"), held, Instant(0));
    let proposals = loop {
        assert!(sim.step());
        let found = initiator_events(&sim).into_iter().find_map(|(_, e)| match e {
            InitiatorEvent::Proposals { proposals, .. } => Some(proposals),
            _ => None,
        });
        if let Some(p) = found {
            break p;
        }
    };
    let order: Vec<AgentId> = proposals.iter().map(|p| p.agent).collect();
    assert_eq!(order, vec![AgentId(0), AgentId(1), AgentId(2)], "best first; the refuser is not a bidder");
    let now = sim.now();
    let stealth = Requirements { stealthy: true, ..Default::default() };
    sim.initiator_mut(T).unwrap().revise(now, &[AgentId(1), AgentId(2), AgentId(3)], Some(stealth)).unwrap();
    sim.flush_leader();
    let msgs: Vec<Message> = sent(&sim, LEADER).into_iter().map(|(_, m)| m).collect();
    let reject = msgs.iter().find(|m| matches!(m.body, Body::RejectProposal(_))).unwrap();
    assert_eq!(reject.body, Body::RejectProposal(RejectReason::Revised));
    assert_eq!(reject.receivers.as_slice(), &[AgentId(0), AgentId(1), AgentId(2)]);
    let revised = msgs.iter().filter(|m| matches!(m.body, Body::Cfp(_))).nth(1).unwrap();
    assert_eq!(revised.conversation.round, 1);
    assert_eq!(revised.receivers.as_slice(), &[AgentId(1), AgentId(2)], "only bidders of the subset");
    let Body::Cfp(spec) = &revised.body else { unreachable!() };
    assert!(spec.requirements.stealthy);
    loop {
        assert!(sim.step());
        if initiator_events(&sim)
            .iter()
            .filter(|(_, e)| matches!(e, InitiatorEvent::Proposals { .. }))
            .count()
            == 2
        {
            break;
        }
    }
    let now = sim.now();
    sim.initiator_mut(T).unwrap().award(now).unwrap();
    sim.flush_leader();
    assert_eq!(awards(&sim), vec![(1, AgentId(1))]);
}

#[test]
fn a_crashed_contractor_that_restarts_has_forgotten_its_task_which_is_reauctioned() {
    let mut sim = table_sim(19, &[0.9, 0.5]);
    sim.work = Some(WorkModel {
        duration: DurationRange::new(Duration(30_000), Duration(30_000)),
        ..Default::default()
    });
    sim.add_task(TaskSpec::new(T, "TrackTask"), config(), Instant(0));
    assert_eq!(run_until_awarded(&mut sim), AgentId(0));
    sim.schedule(Instant(3000), Action::Crash(AgentId(0)));
    sim.schedule(Instant(4000), Action::Restart(AgentId(0)));
    assert!(sim.run(Instant(300_000)));
    assert!(sim.trace.iter().any(|t| matches!(t, Trace::Restarted { agent: AgentId(0), .. })));
    assert_eq!(awards(&sim), vec![(0, AgentId(0)), (1, AgentId(1))]);
    assert!(matches!(
        sim.initiator(T).unwrap().outcome(),
        Some(Outcome::Done { contractor: AgentId(1), round: 1, .. })
    ));
    assert!(sim.violations.is_empty(), "{:?}", sim.violations);
}

#[test]
fn duplicated_and_reordered_messages_award_once() {
    for seed in 0..20 {
        // Every message arrives twice, each copy after 0 to 800 ms: order is anyone's guess.
        let link =
            LinkConfig { latency: DurationRange::new(Duration(0), Duration(800)), loss: 0.0, duplicate: 1.0 };
        let mut sim: Sim<TableBidder> = Sim::new(100 + seed, LEADER, link);
        for b in [0.9, 0.8, 0.7] {
            let mut table = vec![0.0; 8];
            table[7] = b;
            sim.add_robot(TableBidder { bids: table }, ParticipantConfig::default());
        }
        sim.add_task(TaskSpec::new(T, "TrackTask"), config(), Instant(0));
        assert!(sim.run(Instant(300_000)));
        assert_eq!(awards(&sim), vec![(0, AgentId(0))], "seed {seed}");
        assert!(matches!(
            sim.initiator(T).unwrap().outcome(),
            Some(Outcome::Done { contractor: AgentId(0), .. })
        ));
        assert!(sim.violations.is_empty(), "{:?}", sim.violations);
    }
}

#[test]
fn nothing_that_arrives_after_a_task_ended_changes_its_outcome() {
    let mut sim = table_sim(20, &[0.9, 0.8, 0.2]);
    sim.work = Some(WorkModel { renege: 0.5, ..Default::default() });
    // A partition that heals: robot 1 misses the first round entirely.
    sim.partition(&[AgentId(1)], &[LEADER], Instant(0), Instant(5000));
    for t in 0..3 {
        sim.add_task(TaskSpec::new(TaskId(t), "TrackTask"), config(), Instant(u64::from(t) * 100));
    }
    assert!(sim.run(Instant(600_000)));
    let before: Vec<Option<Outcome>> =
        (0..3).map(|t| sim.initiator(TaskId(t)).unwrap().outcome().cloned()).collect();
    sim.replay_all();
    let after: Vec<Option<Outcome>> =
        (0..3).map(|t| sim.initiator(TaskId(t)).unwrap().outcome().cloned()).collect();
    assert_eq!(before, after);
    assert!(sim.violations.is_empty(), "{:?}", sim.violations);
}

#[test]
fn an_award_that_reaches_the_bidder_after_its_proposal_lapsed_is_answered_with_failure() {
    let mut sim = table_sim(21, &[0.9]);
    sim.add_task(TaskSpec::new(T, "TrackTask"), config(), Instant(0));
    sim.run_until(Instant(60));
    // From now on the leader's messages take 5 s: the award comes after the bid's reply-by.
    sim.set_link(
        LEADER,
        AgentId(0),
        LinkConfig { latency: DurationRange::new(Duration(5000), Duration(5000)), ..Default::default() },
    );
    assert!(sim.run(Instant(600_000)));
    let failure = sent(&sim, AgentId(0)).into_iter().find_map(|(_, m)| match m.body {
        Body::Failure(f) => Some(*f),
        _ => None,
    });
    assert_eq!(failure, Some(FailureContent::Lapsed));
    let first = initiator_events(&sim).into_iter().find_map(|(_, e)| match e {
        InitiatorEvent::Reauction { after, .. } => Some(after),
        _ => None,
    });
    assert_eq!(first, Some(RoundEnd::Lapsed { contractor: AgentId(0) }));
    // Never dropped: once its rounds run out the task ends failed, with the reason.
    assert!(matches!(sim.initiator(T).unwrap().outcome(), Some(Outcome::Failed(_))));
}

// --- messages a machine answers by itself --------------------------------------------------------

fn msg(sender: AgentId, to: AgentId, round: u32, body: Body) -> Message {
    Message {
        sender,
        receivers: Receivers::One(to),
        conversation: conversation(round),
        reply_with: None,
        in_reply_to: None,
        reply_by: None,
        body,
    }
}

#[test]
fn a_message_for_the_other_role_is_answered_with_not_understood() {
    let mut p = Participant::new(AgentId(0), TableBidder { bids: vec![] }, ParticipantConfig::default());
    p.handle_message(Instant(0), &msg(LEADER, AgentId(0), 0, Body::Inform(Report::Done)));
    let reply = p.poll_transmit().unwrap();
    assert_eq!(reply.body, Body::NotUnderstood("a participant does not take inform".into()));
    assert_eq!(reply.receivers, Receivers::One(LEADER));
    // Never an answer to a not-understood.
    p.handle_message(Instant(0), &msg(LEADER, AgentId(0), 0, Body::NotUnderstood("x".into())));
    assert_eq!(p.poll_transmit(), None);

    let mut i = Initiator::new(LEADER, TaskSpec::new(T, "x"), [AgentId(0)], config());
    i.start(Instant(0));
    while i.poll_transmit().is_some() {}
    i.handle_message(Instant(0), &msg(AgentId(0), LEADER, 0, Body::Cfp(TaskSpec::new(T, "x").into())));
    assert_eq!(i.poll_transmit().unwrap().body, Body::NotUnderstood("an initiator does not take cfp".into()));
}

#[test]
fn a_proposal_from_a_robot_not_addressed_is_rejected() {
    let mut i = Initiator::new(LEADER, TaskSpec::new(T, "x"), [AgentId(0)], config());
    i.start(Instant(0));
    while i.poll_transmit().is_some() {}
    let bid = Bid::external(0.5).unwrap();
    i.handle_message(Instant(10), &msg(AgentId(5), LEADER, 0, Body::Propose(bid)));
    assert_eq!(i.poll_transmit().unwrap().body, Body::RejectProposal(RejectReason::NotAddressed));
    assert_eq!(i.contractor(), None);
}

#[test]
fn a_cfp_past_its_reply_by_is_not_answered_and_a_busy_robot_refuses() {
    let mut p =
        Participant::new(AgentId(0), TableBidder { bids: vec![0.5; 8] }, ParticipantConfig::default());
    let mut cfp = msg(LEADER, AgentId(0), 0, Body::Cfp(TaskSpec::new(T, "x").into()));
    cfp.reply_by = Some(Instant(100));
    p.handle_message(Instant(101), &cfp);
    assert_eq!(p.poll_transmit(), None, "too late to answer");
    p.handle_message(Instant(50), &cfp);
    assert!(matches!(p.poll_transmit().unwrap().body, Body::Propose(_)));
    let mut other = cfp.clone();
    other.conversation.task = TaskId(3);
    if let Body::Cfp(t) = &mut other.body {
        std::sync::Arc::make_mut(t).id = TaskId(3);
    }
    p.handle_message(Instant(60), &other);
    assert_eq!(p.poll_transmit().unwrap().body, Body::Refuse(armada_cnp::Refusal::because(Constraint::Busy)));
}

#[test]
fn a_restarted_robot_does_not_take_an_award_meant_for_its_earlier_life() {
    let mut i = Initiator::new(LEADER, TaskSpec::new(T, "x"), [AgentId(1)], config());
    let mut table = vec![0.0; 8];
    table[7] = 0.9;
    let bidder = TableBidder { bids: table };
    let mut p = Participant::new(AgentId(1), bidder.clone(), ParticipantConfig::default());
    i.start(Instant(0));
    let cfp = i.poll_transmit().unwrap();
    p.handle_message(Instant(1), &cfp);
    i.handle_message(Instant(2), &p.poll_transmit().unwrap());
    let award = i.poll_transmit().unwrap();
    assert!(matches!(award.body, Body::AcceptProposal(_)));
    // The robot restarts before the award reaches it, then sees the CFP again (a duplicate)
    // and bids anew; the award, quoting the bid of its earlier life, is not for this bid.
    let mut p =
        Participant::new(AgentId(1), bidder, ParticipantConfig { incarnation: 1, ..Default::default() });
    p.handle_message(Instant(3), &cfp);
    assert!(matches!(p.poll_transmit().unwrap().body, Body::Propose(_)));
    p.handle_message(Instant(4), &award);
    assert_eq!(p.contracts(Instant(4)).count(), 0);
    let answer = p.poll_transmit().unwrap();
    assert_eq!(answer.body, Body::Failure(Box::new(FailureContent::Lapsed)));
    // The initiator learns its contractor is gone and auctions the task again.
    i.handle_message(Instant(5), &answer);
    assert_eq!(i.round(), Some(1));
}

#[test]
fn a_pre_mission_award_is_taken_and_a_renege_re_auctions_it_to_the_others() {
    let now = Instant::ZERO;
    let (a, b) = (AgentId(0), AgentId(1));
    let bids = |v: f64| {
        let mut t = vec![0.0; 8];
        t[7] = v;
        TableBidder { bids: t }
    };
    let mut pa = Participant::new(a, bids(0.9), ParticipantConfig::default());
    let mut pb = Participant::new(b, bids(0.4), ParticipantConfig::default());
    let bid = Bid::external(0.9).unwrap();
    assert!(pa.expect_award(conversation(0), bid, now + Duration::from_secs(60)));
    assert!(pa.poll_transmit().is_none(), "standing by a bid sends nothing");
    let mut init = Initiator::awarded(LEADER, TaskSpec::new(T, "EODTask"), [a, b], config(), a, bid, now);
    assert_eq!(init.contractor(), Some(a));
    let award = init.poll_transmit().unwrap();
    assert!(matches!(award.body, Body::AcceptProposal(_)) && award.receivers == Receivers::One(a));
    assert!(award.in_reply_to.is_none());
    pa.handle_message(now, &award);
    assert!(matches!(pa.poll_event(), Some(ParticipantEvent::Awarded { .. })));
    // It reneges: the task goes to round 1, without it.
    let t1 = now + Duration::from_secs(5);
    pa.renege(t1, conversation(0), Requirements::default(), String::from("its drive failed")).unwrap();
    let failure = pa.poll_transmit().unwrap();
    init.handle_message(t1, &failure);
    let cfp = init.poll_transmit().unwrap();
    assert_eq!(cfp.conversation, conversation(1));
    assert_eq!(cfp.receivers, Receivers::One(b), "the reneging robot is excluded");
    pb.handle_message(t1, &cfp);
    let proposal = pb.poll_transmit().unwrap();
    init.handle_message(t1, &proposal);
    init.handle_timeout(t1 + Duration::from_secs(2));
    assert_eq!(init.contractor(), Some(b));
    // A contractor that never took the pre-mission award (the message lost) is presumed lost
    // after the progress deadline, and the task auctioned again.
    let mut lost = Initiator::awarded(LEADER, TaskSpec::new(T, "EODTask"), [a, b], config(), a, bid, now);
    let _ = lost.poll_transmit();
    lost.handle_timeout(now + Duration::from_secs(10));
    let again = lost.poll_transmit().unwrap();
    assert!(matches!(again.body, Body::Cfp(_)) && again.conversation == conversation(1));
}

/// Robot 0 bids `slow` for task 7; robot 1 bids `fast` for it but is busy with task 3 first.
/// Both yield at 150%; the leader challenges running contracts with a robot that is freed.
fn busy_better_robot(slow: f64, fast: f64, rounds: u32) -> Sim<TableBidder> {
    let mut sim = Sim::new(5, LEADER, LinkConfig::default());
    sim.work = None;
    sim.challenge_when_free = true;
    let pconfig = ParticipantConfig { yield_margin: Some(150), ..ParticipantConfig::default() };
    let mut slow_table = vec![0.0; 8];
    slow_table[7] = slow;
    let mut fast_table = vec![0.0; 8];
    fast_table[3] = 0.9;
    fast_table[7] = fast;
    sim.add_robot(TableBidder { bids: slow_table }, pconfig);
    sim.add_robot(TableBidder { bids: fast_table }, pconfig);
    let config = InitiatorConfig { max_rounds: rounds, ..config() };
    sim.add_task(TaskSpec::new(TaskId(3), "first"), config, Instant(0));
    sim.add_task(TaskSpec::new(T, "second"), config, Instant(100));
    assert_eq!(run_until_awarded(&mut sim), AgentId(0), "robot 1 is busy, so robot 0 takes task 7");
    sim.run_until(Instant(5_000));
    let first = ConversationId { initiator: LEADER, task: TaskId(3), round: 0 };
    sim.act(AgentId(1), |p, now| p.complete(now, first, Report::Done)).unwrap().unwrap();
    sim.run_until(Instant(15_000));
    sim
}

#[test]
fn a_contractor_yields_to_a_freed_robot_much_better_placed() {
    let sim = busy_better_robot(0.3, 0.9, 5);
    assert!(sim.violations.is_empty(), "{:?}", sim.violations);
    assert_eq!(awards(&sim).into_iter().filter(|(r, _)| *r <= 1).collect::<Vec<_>>().len(), 3);
    assert_eq!(sim.contractors(T), vec![AgentId(1)], "the freed robot now holds task 7");
    let yielded = initiator_events(&sim).into_iter().find_map(|(_, e)| match e {
        InitiatorEvent::Reauction { round, after: RoundEnd::Yielded { contractor, reason } } => {
            Some((round, contractor, reason))
        }
        _ => None,
    });
    let (round, contractor, reason) = yielded.expect("a yield");
    assert_eq!((round, contractor), (1, AgentId(0)));
    assert_eq!(reason, "another robot bids 0.900, 3.0 times its own 0.300");
    assert!(sim.initiator(T).unwrap().task().excluded.is_empty(), "a yielder is not excluded");
    assert!(
        participant_events(&sim, AgentId(0))
            .iter()
            .any(|(_, e)| matches!(e, ParticipantEvent::Yielded { .. }))
    );
    // The challenge went only to the freed robot, and the offer to the contractor quoted its bid.
    let leader = sent(&sim, LEADER);
    let challenge_cfp = leader
        .iter()
        .find(|(_, m)| {
            m.conversation.task == T && m.conversation.round == 1 && matches!(m.body, Body::Cfp(_))
        })
        .unwrap();
    assert_eq!(challenge_cfp.1.receivers.as_slice(), &[AgentId(1)]);
    assert!(leader.iter().any(|(_, m)| m.receivers.as_slice() == [AgentId(0)]
        && matches!(&m.body, Body::Inform(Report::Challenge(b)) if b.value == 0.9)));
}

#[test]
fn a_contractor_keeps_its_task_against_a_bid_not_much_better_and_the_round_is_not_spent() {
    // 0.4 is less than 150% of 0.3: robot 0 keeps task 7 and says so.
    let mut sim = busy_better_robot(0.3, 0.4, 2);
    assert!(sim.violations.is_empty(), "{:?}", sim.violations);
    assert_eq!(sim.contractors(T), vec![AgentId(0)]);
    let rejected = participant_events(&sim, AgentId(1)).into_iter().any(|(_, e)| {
        matches!(
            e,
            ParticipantEvent::Lost { conversation, reason: LostReason::Rejected(RejectReason::Outbid) }
                if conversation.task == T && conversation.round == 1
        )
    });
    assert!(rejected, "the challenger is told at once");
    let kept = sent(&sim, AgentId(0)).into_iter().any(|(_, m)| {
        m.conversation.round == 0
            && matches!(m.body, Body::Inform(Report::Progress))
            && m.in_reply_to.is_some()
    });
    assert!(kept);
    // Two rounds allowed: the failed challenge (round 1) does not count, so a renege still
    // re-auctions task 7 (round 2) rather than failing it.
    sim.act(AgentId(0), |p, now| p.renege(now, conversation(0), Requirements::default(), "its drive failed"))
        .unwrap()
        .unwrap();
    sim.run_until(Instant(30_000));
    assert_eq!(sim.contractors(T), vec![AgentId(1)]);
    assert!(awards(&sim).contains(&(2, AgentId(1))), "{:?}", awards(&sim));
}

#[test]
fn a_challenge_needs_a_contract_and_a_robot_to_ask() {
    let mut i = Initiator::new(LEADER, TaskSpec::new(T, "t"), [AgentId(0), AgentId(1)], config());
    assert_eq!(i.challenge(Instant(0), [AgentId(1)]), Err(armada_cnp::initiator::InitiatorError::NotAwarded));
    let bid = Bid::external(0.5).unwrap();
    let mut i = Initiator::awarded(
        LEADER,
        TaskSpec::new(T, "t"),
        [AgentId(0), AgentId(1)],
        config(),
        AgentId(0),
        bid,
        Instant(0),
    );
    use armada_cnp::initiator::InitiatorError;
    assert_eq!(
        i.challenge(Instant(1), [AgentId(0)]),
        Err(InitiatorError::NoChallengers),
        "not the contractor"
    );
    assert_eq!(
        i.challenge(Instant(1), [AgentId(9)]),
        Err(InitiatorError::NoChallengers),
        "not a participant"
    );
    assert_eq!(i.challenge(Instant(1), [AgentId(1)]), Ok(()));
    assert_eq!(i.challenge(Instant(2), [AgentId(1)]), Err(InitiatorError::Challenging));
}

#[test]
fn a_renege_with_a_sighting_moves_the_next_cfp_to_where_the_target_was_seen() {
    let mut sim: Sim<RobotProfile> = Sim::new(17, LEADER, LinkConfig::default());
    sim.work = None;
    sim.add_robot(robot("usv1", VehicleType::Usv, [0.0, 0.0], &[]), ParticipantConfig::default());
    sim.add_robot(robot("usv2", VehicleType::Usv, [900.0, 0.0], &[]), ParticipantConfig::default());
    let mut task = TaskSpec::new(T, "TrackTask").at([100.0, 0.0]);
    task.velocity = Some([2.0, 0.0]);
    sim.add_task(task, config(), Instant(0));
    assert_eq!(run_until_awarded(&mut sim), AgentId(0));
    let seen = armada_cnp::Sighting { location: [700.0, 50.0], velocity: [1.5, -0.5] };
    sim.act(AgentId(0), |p, now| {
        p.renege_tracking(now, conversation(0), Requirements::default(), "lost the target", seen)
    })
    .unwrap()
    .unwrap();
    assert_eq!(run_until_awarded(&mut sim), AgentId(1), "the robot near the target's new place");
    let Some(Body::Cfp(spec)) =
        sent(&sim, LEADER).into_iter().map(|(_, m)| m.body).filter(|b| matches!(b, Body::Cfp(_))).nth(1)
    else {
        panic!("no second CFP")
    };
    assert_eq!(spec.location, Some([700.0, 50.0]));
    assert_eq!(spec.velocity, Some([1.5, -0.5]));
}
