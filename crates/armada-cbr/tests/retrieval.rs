//! Retrieval rankings for a fixed library and fixed queries, as snapshots: exact matches,
//! partial matches, and queries with no branch for their value (the walk backtracks to the
//! nearest branch). Every ranking must equal the linear scan's.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

mod common;

use armada_cbr::case::{Case, CaseKind, IndexValue, Rating};
use armada_cbr::{CaseStore, MemoryStore, Query, Timestamp, render};
use common::{goto_case, sym};

fn num(x: f64) -> IndexValue {
    IndexValue::Number(x)
}

fn case(id: &str, index: &[(&str, IndexValue)], rating: Rating) -> Case {
    let mut c = goto_case(id, index);
    c.rating = rating;
    if let Some(IndexValue::Number(n)) = c.index.get("NumberOfRobots") {
        // Keep the index true to the mission: one robot FSA per robot the index says.
        let template = c.mission.robots[0].clone();
        c.mission.robots = (1..=*n as usize)
            .map(|i| armada_mission::RobotMission { id: format!("robot{i}"), ..template.clone() })
            .collect();
    }
    c
}

fn library() -> MemoryStore {
    let unrated = Rating::default();
    let any = IndexValue::Any;
    let mut s = MemoryStore::new();
    let cases = vec![
        case(
            "intercept-surface",
            &[
                ("Task", sym("InterceptTask")),
                ("ENVIRONMENT", sym("SURFACE")),
                ("MISSION_STEALTHINESS", sym("NOT_STEALTHY")),
                ("NumberOfRobots", num(1.0)),
            ],
            unrated,
        ),
        case(
            "intercept-air",
            &[
                ("Task", sym("InterceptTask")),
                ("ENVIRONMENT", sym("AIR")),
                ("MISSION_STEALTHINESS", sym("NOT_STEALTHY")),
                ("NumberOfRobots", num(1.0)),
            ],
            unrated,
        ),
        case(
            "intercept-stealthy",
            &[
                ("Task", sym("InterceptTask")),
                ("ENVIRONMENT", any.clone()),
                ("MISSION_STEALTHINESS", sym("STEALTHY")),
                ("NumberOfRobots", num(1.0)),
            ],
            unrated,
        ),
        case(
            "intercept-pair",
            &[
                ("Task", sym("InterceptTask")),
                ("ENVIRONMENT", sym("SURFACE")),
                ("MISSION_STEALTHINESS", sym("NOT_STEALTHY")),
                ("NumberOfRobots", num(2.0)),
            ],
            unrated,
        ),
        case(
            "track",
            &[
                ("Task", sym("TrackTask")),
                ("MISSION_STEALTHINESS", sym("NOT_STEALTHY")),
                ("NumberOfRobots", num(1.0)),
            ],
            unrated,
        ),
        case(
            "track-stealthy",
            &[
                ("Task", sym("TrackTask")),
                ("MISSION_STEALTHINESS", sym("STEALTHY")),
                ("NumberOfRobots", num(1.0)),
            ],
            Rating { good: 3, bad: 0 },
        ),
        case(
            "track-stealthy-old",
            &[
                ("Task", sym("TrackTask")),
                ("MISSION_STEALTHINESS", sym("STEALTHY")),
                ("NumberOfRobots", num(1.0)),
            ],
            Rating { good: 0, bad: 2 },
        ),
        case(
            "observe-underwater",
            &[
                ("Task", sym("ObserveTask")),
                ("ENVIRONMENT", sym("UNDERWATER")),
                ("SONAR", sym("True")),
                ("NumberOfRobots", num(1.0)),
            ],
            unrated,
        ),
        case(
            "observe-surface",
            &[("Task", sym("ObserveTask")), ("ENVIRONMENT", sym("SURFACE")), ("NumberOfRobots", num(1.0))],
            unrated,
        ),
        case(
            "eod-ground",
            &[("Task", sym("EODTask")), ("ENVIRONMENT", sym("GROUND")), ("NumberOfRobots", num(1.0))],
            unrated,
        ),
        case(
            "eod-surface",
            &[("Task", sym("EODTask")), ("ENVIRONMENT", sym("SURFACE")), ("NumberOfRobots", num(1.0))],
            Rating { good: 0, bad: 2 },
        ),
        case(
            "mad-air",
            &[
                ("Task", sym("MADTask")),
                ("ENVIRONMENT", sym("AIR")),
                ("MAD", sym("True")),
                ("NumberOfRobots", num(1.0)),
            ],
            unrated,
        ),
        case(
            "inspect-cbl",
            &[
                ("Task", sym("InspectTask")),
                ("ENVIRONMENT", sym("SURFACE")),
                ("Localization", sym("UseMaps")),
                ("HandlesEnemy", sym("True")),
                ("NumberOfRobots", num(1.0)),
            ],
            unrated,
        ),
    ];
    for c in cases {
        s.insert(c).unwrap();
    }
    s
}

fn ranking(store: &MemoryStore, kind: Option<CaseKind>, pairs: &[&str], n: usize) -> String {
    let q = Query::from_pairs(kind, pairs.iter().copied()).unwrap();
    let found = store.retrieve(&q, n);
    assert_eq!(found, store.index().retrieve_by_scan(&q, n), "the tree walk and the scan agree");
    format!("query {}\n{}", q.describe(), render::matches(&found))
}

#[test]
fn exact_matches_rank_first() {
    let s = library();
    insta::assert_snapshot!(
        "exact_intercept_air",
        ranking(
            &s,
            Some(CaseKind::Task),
            &[
                "Task=InterceptTask",
                "ENVIRONMENT=AIR",
                "MISSION_STEALTHINESS=NOT_STEALTHY",
                "NumberOfRobots=1"
            ],
            4
        )
    );
}

#[test]
fn ratings_order_cases_of_equal_similarity() {
    let s = library();
    insta::assert_snapshot!(
        "exact_track_stealthy_by_rating",
        ranking(&s, Some(CaseKind::Task), &["Task=TrackTask", "MISSION_STEALTHINESS=STEALTHY"], 3)
    );
}

#[test]
fn partial_matches_say_what_did_not_match() {
    let s = library();
    insta::assert_snapshot!(
        "partial_intercept_underwater_three_robots",
        ranking(
            &s,
            Some(CaseKind::Task),
            &[
                "Task=InterceptTask",
                "ENVIRONMENT=UNDERWATER",
                "MISSION_STEALTHINESS=NOT_STEALTHY",
                "NumberOfRobots=3"
            ],
            4
        )
    );
}

#[test]
fn numbers_take_the_nearest_branch() {
    let s = library();
    insta::assert_snapshot!(
        "partial_intercept_surface_three_robots",
        ranking(
            &s,
            Some(CaseKind::Task),
            &["Task=InterceptTask", "ENVIRONMENT=SURFACE", "NumberOfRobots=3"],
            3
        )
    );
}

#[test]
fn a_task_with_no_branch_backtracks_to_the_nearest_cases() {
    let s = library();
    insta::assert_snapshot!(
        "no_branch_sentry_surface",
        ranking(&s, Some(CaseKind::Task), &["Task=SentryTask", "ENVIRONMENT=SURFACE", "NumberOfRobots=1"], 5)
    );
}

#[test]
fn an_environment_with_no_branch_stays_within_the_task() {
    let s = library();
    insta::assert_snapshot!(
        "no_branch_observe_air",
        ranking(&s, Some(CaseKind::Task), &["Task=ObserveTask", "ENVIRONMENT=AIR", "SONAR=True"], 3)
    );
}

#[test]
fn features_outside_the_tree_levels_count_at_the_leaves() {
    let s = library();
    insta::assert_snapshot!(
        "leaf_features_inspect",
        ranking(&s, None, &["Task=InspectTask", "Localization=UseMaps", "HandlesEnemy=False"], 2)
    );
}

#[test]
fn a_kind_the_library_lacks_finds_nothing() {
    let s = library();
    assert_eq!(
        ranking(&s, Some(CaseKind::RuntimeLeader), &["MISSION=NMC"], 3),
        "query runtime-leader: MISSION=NMC\nno case of that kind in the library\n"
    );
}

#[test]
fn retrieval_is_deterministic_and_top_n_is_a_prefix() {
    let s = library();
    let q = Query::from_pairs(Some(CaseKind::Task), ["Task=InterceptTask", "ENVIRONMENT=GROUND"]).unwrap();
    let all = s.retrieve(&q, 100);
    assert_eq!(all.len(), s.len());
    for n in 0..all.len() {
        assert_eq!(s.retrieve(&q, n), all[..n].to_vec());
    }
    assert_eq!(s.retrieve(&q, 100), all);
    // A copy of the library built in another order answers the same.
    let mut reversed = MemoryStore::new();
    let mut ids: Vec<String> = s.list().unwrap().into_iter().map(|c| c.id).collect();
    ids.reverse();
    for id in ids {
        reversed.insert(s.get(&id).unwrap()).unwrap();
    }
    assert_eq!(reversed.retrieve(&q, 100), all);
}

#[test]
fn fig8s_task_retrieves_the_aerial_intercept_from_the_builtin_library() {
    // The request of the paper's Fig. 8.
    let text = "overlay shore_ovl\ncnp CNP_MODE_PERMISSION\n\
        global-feature 0 41.00 1 3 \"NumberOfRobots\"\noption 0 \"N/A\"\n\
        global-feature 1 5.00 1 2 \"MaxVelocity\"\noption 0 \"N/A\"\n\
        global-feature 2 0.25 1 1 \"Aggressiveness\"\noption 0 \"N/A\"\n\
        task 2 \"InterceptTask\"\ncoordinate 410.88 254.08\n\
        feature 0 0.00 4 0 \"ENVIRONMENT\"\noption 0 \"AIR\"\noption 1 \"SURFACE\"\noption 2 \"UNDERWATER\"\noption 3 \"GROUND\"\n\
        feature 1 1.00 2 0 \"MISSION_STEALTHINESS\"\noption 0 \"STEALTHY\"\noption 1 \"NOT_STEALTHY\"\n";
    let request = armada_mission::request::feature_data::parse(text).unwrap();
    let store = MemoryStore::with_builtin(Timestamp(0)).unwrap();
    let q = Query::for_task(&request.tasks[0], 1);
    let found = store.retrieve(&q, 3);
    assert_eq!(found[0].case_id, "intercept-air");
    assert_eq!(found[0].branch, armada_cbr::Branch::Exact);
    assert_eq!(found, store.index().retrieve_by_scan(&q, 3));
}

/// SplitMix64, for a generated library that is the same on every run.
struct Rng(u64);

impl Rng {
    fn below(&mut self, n: u64) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        (z ^ (z >> 31)) % n
    }
}

#[test]
fn the_tree_walk_always_agrees_with_the_scan() {
    use armada_cbr::{CaseIndex, IndexEntry};
    let tasks = ["InterceptTask", "TrackTask", "EODTask", "MADTask", "SentryTask"];
    let envs = ["AIR", "SURFACE", "UNDERWATER", "GROUND"];
    let mut rng = Rng(7);
    let pick = |rng: &mut Rng, items: &[&str]| items[rng.below(items.len() as u64) as usize].to_string();
    let mut index = CaseIndex::new();
    for i in 0..3000 {
        let mut e = IndexEntry {
            id: format!("c{:04}", rng.below(10_000)),
            name: format!("case {i}"),
            kind: if rng.below(10) == 0 { CaseKind::RuntimeLeader } else { CaseKind::Task },
            index: Default::default(),
            weights: Default::default(),
            // Few distinct ratings, so many scores tie and ids must break them.
            rating: Rating { good: rng.below(3) as u32, bad: rng.below(2) as u32 },
        };
        e.index.insert("Task".into(), sym(&pick(&mut rng, &tasks)));
        if rng.below(4) > 0 {
            let env = if rng.below(8) == 0 { IndexValue::Any } else { sym(&pick(&mut rng, &envs)) };
            e.index.insert("ENVIRONMENT".into(), env);
        }
        e.index.insert("NumberOfRobots".into(), num((1 + rng.below(4)) as f64));
        for s in ["EO_IR", "SAR", "MAD"] {
            if rng.below(2) == 0 {
                e.index.insert(s.into(), sym(if rng.below(2) == 0 { "True" } else { "False" }));
            }
        }
        if rng.below(20) == 0 {
            e.index.insert("Localization".into(), sym("UseMaps"));
        }
        if rng.below(10) == 0 {
            e.weights.insert("ENVIRONMENT".into(), rng.below(101) as f64 / 100.0);
        }
        if rng.below(15) == 0 {
            e.weights.insert("Task".into(), 0.0);
        }
        index.insert(e).unwrap();
    }
    for _ in 0..300 {
        let kind = match rng.below(5) {
            0 => None,
            1 => Some(CaseKind::RuntimeLeader),
            _ => Some(CaseKind::Task),
        };
        let mut q = Query::new(kind);
        if rng.below(5) > 0 {
            let t = if rng.below(6) == 0 { "HostageTask".to_string() } else { pick(&mut rng, &tasks) };
            q = q.with("Task", sym(&t));
        }
        if rng.below(3) > 0 {
            q = q.with("ENVIRONMENT", sym(&pick(&mut rng, &envs)));
        }
        if rng.below(2) == 0 {
            q = q.with("NumberOfRobots", num((1 + rng.below(6)) as f64));
        }
        for s in ["EO_IR", "SAR", "MAD", "Localization"] {
            if rng.below(3) == 0 {
                q = q.with(s, sym(if rng.below(2) == 0 { "True" } else { "UseMaps" }));
            }
        }
        let n = 1 + rng.below(12) as usize;
        assert_eq!(index.retrieve(&q, n), index.retrieve_by_scan(&q, n), "{}", q.describe());
    }
}

/// Property: over many seeded libraries (sizes from empty to past several leaves, few distinct
/// values and ratings so that scores tie and ids must break the ties, cases with weights of
/// their own, "any" values, missing features) and queries that ask values no case has at any
/// level (an unknown task type, environment, stealth or sensor value, a number where cases
/// have symbols and a symbol where they have numbers, a feature no case has), the tree walk
/// returns exactly the scan's top N, also after cases are removed, replaced and re-rated.
#[test]
fn the_tree_walk_agrees_with_the_scan_on_values_no_case_has() {
    use armada_cbr::{CaseIndex, IndexEntry};
    let tasks = ["InterceptTask", "TrackTask", "EODTask"];
    let envs = ["AIR", "SURFACE", "UNDERWATER"];
    let stealth = ["STEALTHY", "NOT_STEALTHY"];
    let sensors = ["EO_IR", "SAR", "MAD", "SONAR", "CAMERA"];
    let pick = |rng: &mut Rng, items: &[&str]| items[rng.below(items.len() as u64) as usize].to_string();
    // A value from the known ones, or now and then one no case has.
    let ask = |rng: &mut Rng, items: &[&str], unknown: &str| match rng.below(6) {
        0 => sym(unknown),
        1 => num(rng.below(3) as f64),
        _ => sym(&pick(rng, items)),
    };
    let mut rng = Rng(0x5EED);
    for round in 0..40 {
        let size = match round % 4 {
            0 => rng.below(6) as usize,
            1 => rng.below(40) as usize,
            _ => 50 + rng.below(600) as usize,
        };
        let mut index = CaseIndex::new();
        let mut ids = Vec::new();
        for i in 0..size {
            let kind = match rng.below(12) {
                0 => CaseKind::RuntimeLeader,
                1 => CaseKind::RuntimeBidder,
                _ => CaseKind::Task,
            };
            let mut e = IndexEntry {
                id: format!("k{:04}", rng.below(5_000)),
                name: format!("case {i}"),
                kind,
                index: Default::default(),
                weights: Default::default(),
                rating: Rating { good: rng.below(3) as u32, bad: rng.below(2) as u32 },
            };
            match rng.below(10) {
                0 => {}
                1 => {
                    e.index.insert("Task".into(), IndexValue::Any);
                }
                _ => {
                    e.index.insert("Task".into(), sym(&pick(&mut rng, &tasks)));
                }
            }
            if rng.below(5) > 0 {
                let v = if rng.below(8) == 0 { IndexValue::Any } else { sym(&pick(&mut rng, &envs)) };
                e.index.insert("ENVIRONMENT".into(), v);
            }
            if rng.below(2) == 0 {
                e.index.insert("MISSION_STEALTHINESS".into(), sym(&pick(&mut rng, &stealth)));
            }
            if rng.below(4) > 0 {
                e.index.insert("NumberOfRobots".into(), num((1 + rng.below(3)) as f64));
            }
            for s in sensors {
                match rng.below(5) {
                    0 => {
                        e.index.insert(s.into(), sym("True"));
                    }
                    1 => {
                        e.index.insert(s.into(), sym("False"));
                    }
                    2 if rng.below(4) == 0 => {
                        e.index.insert(s.into(), IndexValue::Any);
                    }
                    _ => {}
                }
            }
            if rng.below(8) == 0 {
                e.weights.insert(
                    pick(&mut rng, &["ENVIRONMENT", "Task", "SAR", "NumberOfRobots"]),
                    rng.below(5) as f64 / 4.0,
                );
            }
            ids.push(e.id.clone());
            index.insert(e).unwrap();
        }
        let check = |index: &CaseIndex, rng: &mut Rng| {
            for _ in 0..40 {
                let kind = match rng.below(6) {
                    0 => None,
                    1 => Some(CaseKind::RuntimeLeader),
                    _ => Some(CaseKind::Task),
                };
                let mut q = Query::new(kind);
                if rng.below(6) > 0 {
                    q = q.with("Task", ask(rng, &tasks, "UnheardOfTask"));
                }
                if rng.below(4) > 0 {
                    q = q.with("ENVIRONMENT", ask(rng, &envs, "SPACE"));
                }
                if rng.below(2) == 0 {
                    q = q.with("MISSION_STEALTHINESS", ask(rng, &stealth, "SOMEWHAT"));
                }
                if rng.below(2) == 0 {
                    let v = if rng.below(6) == 0 { sym("MANY") } else { num(rng.below(6) as f64) };
                    q = q.with("NumberOfRobots", v);
                }
                for s in sensors {
                    if rng.below(3) == 0 {
                        q = q.with(s, ask(rng, &["True", "False"], "Maybe"));
                    }
                }
                if rng.below(10) == 0 {
                    q = q.with("NoCaseHasThis", sym("x"));
                }
                let n = 1 + rng.below(15) as usize;
                assert_eq!(index.retrieve(&q, n), index.retrieve_by_scan(&q, n), "{}", q.describe());
            }
        };
        check(&index, &mut rng);
        if !ids.is_empty() {
            for _ in 0..1 + ids.len() / 10 {
                let id = &ids[rng.below(ids.len() as u64) as usize];
                match rng.below(2) {
                    0 => {
                        index.remove(id);
                    }
                    _ => {
                        index.set_rating(id, Rating { good: rng.below(4) as u32, bad: 0 });
                    }
                }
            }
            check(&index, &mut rng);
        }
    }
}
