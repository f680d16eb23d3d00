//! A synthetic case library for benchmarks: generated index entries in the request's
//! vocabulary (task types, environments, stealth, sensors, team sizes, mission types) with
//! varied ratings and weights, queries against them (a tenth asking a task type no case has,
//! so the walk must backtrack), and a small mission to give each generated case. Seeded, so
//! every run measures the same library.

use crate::case::{Case, CaseKind, IndexValue, Rating};
use crate::{IndexEntry, Query, Timestamp};
use armada_mission::fsa::{Editor, Fsa, Mission, Params, RobotMission, State, Transition};
use std::collections::BTreeMap;

/// SplitMix64: a small deterministic generator, so every run benchmarks the same library.
pub struct Rng(u64);

impl Rng {
    /// A generator started from `seed`.
    pub fn new(seed: u64) -> Rng {
        Rng(seed)
    }

    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }

    fn pick<'a>(&mut self, items: &[&'a str]) -> &'a str {
        items[self.below(items.len() as u64) as usize]
    }

    fn chance(&mut self, percent: u64) -> bool {
        self.below(100) < percent
    }
}

const TASKS: &[&str] = &[
    "InterceptTask",
    "TrackTask",
    "ObserveTask",
    "InspectTask",
    "EODTask",
    "MineTask",
    "MineOceanTask",
    "MADTask",
    "SARTask",
    "EOIRTask",
    "BiohazardTask",
    "CommunicationsTask",
    "HostageTask",
    "LoiterTask",
    "NavalReconTask",
    "SearchAndRescueTask",
    "SearchUAVTask",
    "SearchUUVTask",
    "SentryTask",
    "ShoreProtectionTask",
    "SteerpointTask",
    "WaypointsTask",
    "WeaponReleaseTask",
];
const ENVIRONMENTS: &[&str] = &["AIR", "SURFACE", "UNDERWATER", "GROUND"];
const STEALTH: &[&str] = &["STEALTHY", "NOT_STEALTHY"];
const SENSORS: &[&str] = &["EO_IR", "EO_ESM", "SAR", "MAD", "SONAR", "RADAR", "CAMERA"];
const MISSIONS: &[&str] = &["NMC", "VESSEL_INTERCEPTION", "TARGET_TRACKING", "CARGO_INSPECTION"];

fn sym(s: &str) -> IndexValue {
    IndexValue::symbol(s)
}

/// One generated case's index entry.
pub fn entry(rng: &mut Rng, i: usize) -> IndexEntry {
    let mut index = BTreeMap::new();
    let kind = match rng.below(100) {
        0 => CaseKind::RuntimeLeader,
        1 => CaseKind::RuntimeBidder,
        _ => CaseKind::Task,
    };
    if kind == CaseKind::Task {
        index.insert("Task".to_string(), sym(rng.pick(TASKS)));
    } else {
        index.insert("MISSION".to_string(), sym(rng.pick(MISSIONS)));
    }
    let env = if rng.chance(10) { IndexValue::Any } else { sym(rng.pick(ENVIRONMENTS)) };
    index.insert("ENVIRONMENT".to_string(), env);
    if rng.chance(80) {
        let stealth = if rng.chance(10) { IndexValue::Any } else { sym(rng.pick(STEALTH)) };
        index.insert("MISSION_STEALTHINESS".to_string(), stealth);
    }
    index.insert("NumberOfRobots".to_string(), IndexValue::Number((1 + rng.below(8)) as f64));
    for s in SENSORS {
        if rng.chance(40) {
            index.insert(s.to_string(), sym(if rng.chance(50) { "True" } else { "False" }));
        }
    }
    if rng.chance(5) {
        index.insert("Localization".to_string(), sym(if rng.chance(50) { "UseMaps" } else { "GPS" }));
    }
    let mut weights = BTreeMap::new();
    if rng.chance(3) {
        weights.insert("ENVIRONMENT".to_string(), rng.below(101) as f64 / 100.0);
    }
    let rating = Rating { good: rng.below(6) as u32, bad: rng.below(4) as u32 };
    IndexEntry {
        id: format!("gen-{i:06}"),
        name: format!("generated case {i}"),
        kind,
        index,
        weights,
        rating,
    }
}

/// One generated query: usually a task query asking most features; some ask a task type no
/// case has, so the walk must backtrack.
pub fn query(rng: &mut Rng) -> Query {
    let mut q = if rng.chance(5) {
        Query::new(Some(CaseKind::RuntimeLeader)).with("MISSION", sym(rng.pick(MISSIONS)))
    } else {
        let task = if rng.chance(10) { "UnheardOfTask" } else { rng.pick(TASKS) };
        Query::new(Some(CaseKind::Task)).with("Task", sym(task))
    };
    q = q.with("ENVIRONMENT", sym(rng.pick(ENVIRONMENTS)));
    if rng.chance(70) {
        q = q.with("MISSION_STEALTHINESS", sym(rng.pick(STEALTH)));
    }
    q = q.with("NumberOfRobots", IndexValue::Number((1 + rng.below(10)) as f64));
    for s in SENSORS {
        if rng.chance(30) {
            q = q.with(*s, sym(if rng.chance(50) { "True" } else { "False" }));
        }
    }
    q
}

/// A one-robot mission that goes to a point and stops: the FSA each generated case carries.
pub fn goto_mission(id: &str) -> Mission {
    let goal = armada_mission::Value::point([100.0, 100.0]);
    let state = |id: &str, behavior: &str, params: Params| State {
        id: id.into(),
        behavior: behavior.into(),
        params,
        run: None,
        editor: Editor::default(),
    };
    let mut m = Mission::new(id);
    m.robots.push(RobotMission {
        id: "robot1".into(),
        actuator: Params::new(),
        editor: Editor::default(),
        fsa: Fsa {
            name: None,
            start: "Start".into(),
            editor: Editor::default(),
            anchor: None,
            states: vec![
                state("Start", "Stop", Params::new()),
                state("Go", "GoTo", [("Goal_Location".to_string(), goal.clone())].into()),
                state("Done", "Stop", Params::new()),
            ],
            transitions: vec![
                Transition {
                    from: "Start".into(),
                    to: "Go".into(),
                    trigger: "Immediate".into(),
                    params: Params::new(),
                    editor: Editor::default(),
                },
                Transition {
                    from: "Go".into(),
                    to: "Done".into(),
                    trigger: "AtGoal".into(),
                    params: [("Goal_Location".to_string(), goal)].into(),
                    editor: Editor::default(),
                },
            ],
        },
    });
    m
}

/// `n` generated entries from `seed`, ids `gen-000000` upwards.
pub fn library(n: usize, seed: u64) -> (Vec<IndexEntry>, Rng) {
    let mut rng = Rng::new(seed);
    let entries = (0..n).map(|i| entry(&mut rng, i)).collect();
    (entries, rng)
}

/// A whole case for a generated entry: its index, and the small mission of [`goto_mission`].
pub fn case(e: &IndexEntry) -> Case {
    Case {
        id: e.id.clone(),
        name: e.name.clone(),
        kind: e.kind,
        index: e.index.clone(),
        weights: e.weights.clone(),
        slots: Vec::new(),
        mission: goto_mission(&e.id),
        author: "bench".into(),
        notes: String::new(),
        rating: e.rating,
        created: Timestamp(0),
        updated: Timestamp(0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::CaseIndex;

    #[test]
    fn the_library_is_seeded_and_the_tree_agrees_with_the_scan() {
        let (a, mut rng) = library(300, 9);
        let (b, _) = library(300, 9);
        assert_eq!(a.len(), 300);
        assert_eq!(format!("{a:?}"), format!("{b:?}"));
        let mut index = CaseIndex::new();
        for e in &a {
            index.insert(e.clone()).unwrap();
        }
        index.build();
        for _ in 0..50 {
            let q = query(&mut rng);
            assert_eq!(index.retrieve(&q, 5), index.retrieve_by_scan(&q, 5), "{}", q.describe());
        }
        assert!(case(&a[0]).mission.robots.len() == 1);
    }
}
