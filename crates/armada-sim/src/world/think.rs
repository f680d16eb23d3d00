//! Thinking and acting: every active robot runs one tick of its FSA on the same picture of the
//! world (a local robot here, a remote one in its own process through a [`Remote`]), in robot
//! order; then, in robot order again, each command is applied and each message sent.

use super::World;
use super::entities::{RemoteReport, Status};
use super::outcome::TraceRecord;
use super::perception::WorldBody;
use crate::remote::{Carried, MessageRef, Remote, RemoteTick, RemoteView, SentCnp, Tag};
use armada_cnp::Message;
use armada_runtime::world::{Command, Mailbox, Notice};
use armada_runtime::{Event, Executor};

/// What a local robot's tick gives the world.
pub(super) struct LocalTick {
    command: Command,
    notices: Vec<Notice>,
    cnp: Vec<Message>,
}

/// What a remote robot reported it did: its command, and the messages it sent by reference
/// (each Contract Net message with its receivers).
pub(super) struct RemoteOut {
    command: Command,
    notices: Vec<MessageRef>,
    cnp: Vec<SentCnp>,
}

/// What a robot's step gives the world.
pub(super) enum StepOut {
    Local(LocalTick),
    Remote(RemoteOut),
}

impl World {
    /// The thinking phase: one tick of every active robot, in robot order; a remote robot's
    /// view is taken in turn, and their ticks come back together. Returns what each robot
    /// gives the world (`None`: a robot that did not think).
    pub(super) fn think(
        &mut self,
        trace: &mut Vec<TraceRecord>,
        remote: Option<&mut dyn Remote>,
    ) -> Vec<Option<StepOut>> {
        let mut outs: Vec<Option<StepOut>> = Vec::with_capacity(self.robots.len());
        let mut views: Vec<RemoteView> = Vec::new();
        for i in 0..self.robots.len() {
            if self.robots[i].status != Status::Active {
                outs.push(None);
            } else if self.robots[i].remote {
                views.push(self.remote_view(i));
                outs.push(None);
            } else {
                outs.push(self.tick_local(i, trace).map(StepOut::Local));
            }
        }
        if !views.is_empty() {
            let robots: Vec<usize> = views.iter().map(|v| v.robot).collect();
            let now = self.time;
            let mut ticks = match remote {
                Some(remote) => remote.exchange(now, views),
                None => Vec::new(),
            }
            .into_iter();
            // In robot order, as the local robots' ticks.
            for i in robots {
                let tick = ticks.next().unwrap_or_default();
                outs[i] = Some(StepOut::Remote(self.take_remote_tick(i, tick, trace)));
            }
        }
        outs
    }

    /// One tick of local robot `i`'s FSA. The executor comes out of the robot for its tick, so
    /// the body can look at the whole world while the executor changes.
    fn tick_local(&mut self, i: usize, trace: &mut Vec<TraceRecord>) -> Option<LocalTick> {
        let now = self.time;
        let mut exec: Box<Executor> = self.robots[i].exec.take()?;
        let inbox = std::mem::take(&mut self.robots[i].inbox);
        let cnp_inbox = std::mem::take(&mut self.robots[i].cnp_inbox);
        let lost = std::mem::take(&mut self.robots[i].lost_news);
        let mut radio = Mailbox { inbox, cnp_inbox, lost, ..Mailbox::default() };
        let mut body = WorldBody { world: &*self, robot: i, command: Command::default() };
        let events = exec.tick(now, &mut body, &mut radio);
        let command = std::mem::take(&mut body.command);
        self.record_events(i, events, trace);
        let r = &mut self.robots[i];
        if exec.is_finished() {
            r.status = Status::Finished;
        }
        r.exec = Some(exec);
        Some(LocalTick { command, notices: radio.outbox, cnp: radio.cnp_outbox })
    }

    /// A robot's events: the auctions they tell of are followed, and each goes in the trace.
    fn record_events(&mut self, i: usize, events: Vec<Event>, trace: &mut Vec<TraceRecord>) {
        let now = self.time;
        for e in &events {
            if let Event::Cnp(c) = e {
                if matches!(c, armada_runtime::CnpEvent::TookOver { .. }) {
                    self.take_lead(i);
                }
                self.follow_auction(now, c);
            }
        }
        // The id is copied per event, so a tick with none (the most of them) allocates nothing.
        let id = &self.robots[i].id;
        trace.extend(events.into_iter().map(|event| TraceRecord::Robot {
            t: now,
            robot: id.to_string(),
            event,
        }));
    }

    /// What remote robot `i` is given this step: what it perceives, and the messages
    /// delivered to it since its last tick.
    fn remote_view(&mut self, i: usize) -> RemoteView {
        let inbox = std::mem::take(&mut self.robots[i].remote_inbox);
        let perception = self.perception_of(i);
        RemoteView {
            robot: i,
            id: self.robots[i].id.clone(),
            perception,
            notices: inbox.notices,
            cnp: inbox.cnp,
        }
    }

    /// Takes what remote robot `i` reported of its tick (a robot that did not answer keeps
    /// the states and contracts it last reported).
    fn take_remote_tick(&mut self, i: usize, tick: RemoteTick, trace: &mut Vec<TraceRecord>) -> RemoteOut {
        self.record_events(i, tick.events, trace);
        let r = &mut self.robots[i];
        if tick.answered {
            r.remote_report = RemoteReport { states: tick.state, contracts: tick.contracts };
            if tick.finished {
                r.status = Status::Finished;
            }
        }
        RemoteOut { command: tick.command, notices: tick.notices, cnp: tick.cnp }
    }

    /// The acting phase: in robot order, each robot's command is applied and its messages sent.
    pub(super) fn act_out(&mut self, outs: Vec<Option<StepOut>>, trace: &mut Vec<TraceRecord>) {
        let dt = self.scenario.dt;
        for (i, out) in outs.into_iter().enumerate() {
            match out {
                Some(StepOut::Local(tick)) => {
                    self.apply(i, &tick.command, dt, trace);
                    for n in tick.notices {
                        self.send(i, Carried::Here(n));
                    }
                    for m in tick.cnp {
                        let to = self.cnp_receivers(m.receivers.as_slice());
                        self.send_cnp(i, &to, Carried::Here(m));
                    }
                }
                Some(StepOut::Remote(out)) => {
                    self.apply(i, &out.command, dt, trace);
                    let from = self.robots[i].id.clone();
                    for message in out.notices {
                        self.send(i, Carried::Remote(Tag { from: from.clone(), message }));
                    }
                    for SentCnp { message, receivers } in out.cnp {
                        let to = self.cnp_receivers(&receivers);
                        self.send_cnp(i, &to, Carried::Remote(Tag { from: from.clone(), message }));
                    }
                }
                None => {}
            }
        }
    }
}
