//! Property tests: documents survive being written and read back.
//!
//! - a generated request written as `.feature.data`, as TOML or as JSON reads back equal;
//! - a generated mission that validates reads back equal from TOML and from JSON.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

use armada_mission::catalogue::{ParamType, catalogue};
use armada_mission::fsa::{Editor, Fsa, Mission, Params, RobotMission, State, Transition};
use armada_mission::request::{
    CnpMode, Feature, FeatureValue, Request, RobotConstraints, SliderScale, Task, feature_data, toml_form,
};
use armada_mission::validate::validate_mission;
use armada_mission::value::Value;
use proptest::prelude::*;

/// Text a `.feature.data` file can hold in quotes: no double quote, no line break.
fn label() -> impl Strategy<Value = String> {
    "[A-Za-z0-9_ ./:-]{0,12}"
}

fn name() -> impl Strategy<Value = String> {
    "[A-Za-z][A-Za-z0-9_]{0,10}"
}

fn coord() -> impl Strategy<Value = f64> {
    prop_oneof![(-100_000i32..100_000).prop_map(|i| f64::from(i) / 100.0), -1e6f64..1e6, Just(0.0),]
}

fn point() -> impl Strategy<Value = [f64; 2]> {
    (coord(), coord()).prop_map(|(x, y)| [x, y])
}

fn feature_value() -> impl Strategy<Value = FeatureValue> {
    prop_oneof![
        prop::collection::vec(label(), 1..5).prop_flat_map(|options| {
            let n = options.len();
            (Just(options), 0..n).prop_map(|(options, selected)| FeatureValue::Toggle { options, selected })
        }),
        (
            prop_oneof![
                Just(SliderScale::Slider1),
                Just(SliderScale::Slider10),
                Just(SliderScale::Slider100)
            ],
            coord()
        )
            .prop_map(|(scale, value)| FeatureValue::Slider { scale, value }),
        (prop::collection::vec(prop::collection::vec(point(), 3..6), 0..3), 0usize..3)
            .prop_map(|(polygons, selected)| FeatureValue::Polygons { polygons, selected }),
        (prop::collection::vec(label(), 0..3), 0usize..3)
            .prop_filter("a lone \"N/A\" reads back as no strings", |(v, _)| !(v.len() == 1 && v[0] == "N/A"))
            .prop_map(|(values, selected)| FeatureValue::Strings { values, selected }),
    ]
}

/// Features with distinct ids and names; some take names and ids from armada's vocabulary so
/// the TOML short forms are exercised.
fn features() -> impl Strategy<Value = Vec<Feature>> {
    let known = prop_oneof![
        Just(Feature {
            id: 0,
            name: "ENVIRONMENT".into(),
            value: FeatureValue::Toggle {
                options: vec!["AIR".into(), "SURFACE".into(), "UNDERWATER".into(), "GROUND".into()],
                selected: 2
            }
        }),
        Just(Feature {
            id: 3,
            name: "EO_IR".into(),
            value: FeatureValue::Toggle { options: vec!["True".into(), "False".into()], selected: 0 }
        }),
    ];
    let any = (0u32..40, name(), feature_value()).prop_map(|(id, name, value)| Feature { id, name, value });
    prop::collection::vec(prop_oneof![3 => any, 1 => known], 0..5).prop_map(|list| {
        let mut out: Vec<Feature> = Vec::new();
        for f in list {
            if !out.iter().any(|g| g.id == f.id || g.name == f.name) {
                out.push(f);
            }
        }
        out
    })
}

fn task() -> impl Strategy<Value = Task> {
    (
        0u32..1000,
        name(),
        prop::option::of(point()),
        prop::option::of(point()),
        prop::collection::vec(point(), 0..3),
        features(),
        prop::option::of(features()),
    )
        .prop_map(|(id, name, location, geo, via, features, constraints)| Task {
            id,
            name,
            location,
            geo,
            via,
            features,
            constraints,
        })
}

fn request() -> impl Strategy<Value = Request> {
    (
        prop::option::of("[A-Za-z0-9_.]{1,12}"),
        prop::option::of(prop_oneof![
            Just(CnpMode::Disabled),
            Just(CnpMode::Premission),
            Just(CnpMode::Runtime),
            Just(CnpMode::Hybrid)
        ]),
        features(),
        prop::collection::vec(task(), 0..4),
        prop::collection::vec((0u32..20, label(), features()), 0..3),
    )
        .prop_map(|(overlay, cnp, globals, tasks, rcs)| {
            let mut unique_tasks: Vec<Task> = Vec::new();
            for t in tasks {
                if !unique_tasks.iter().any(|u| u.id == t.id) {
                    unique_tasks.push(t);
                }
            }
            let mut robot_constraints: Vec<RobotConstraints> = Vec::new();
            for (id, name, constraints) in rcs {
                if !robot_constraints.iter().any(|r| r.id == id) {
                    robot_constraints.push(RobotConstraints { id, name, constraints });
                }
            }
            Request { overlay, cnp, globals, tasks: unique_tasks, robot_constraints, ..Request::default() }
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn a_request_survives_feature_data(r in request()) {
        let text = feature_data::write(&r).unwrap();
        prop_assert_eq!(feature_data::parse(&text).unwrap(), r);
    }

    #[test]
    fn a_request_survives_toml(r in request()) {
        let text = toml_form::write(&r);
        let back = toml_form::parse(&text).map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
        prop_assert_eq!(back, r);
    }

    #[test]
    fn a_request_survives_json(r in request()) {
        prop_assert_eq!(Request::from_json(&r.to_json()).unwrap(), r);
    }
}

/// A value of a parameter type, within its range.
fn value_of(ty: &ParamType) -> BoxedStrategy<Value> {
    match ty.clone() {
        ParamType::Number { min, max } => (min..=max).prop_map(Value::Float).boxed(),
        ParamType::Integer { min, max } => (min..=max).prop_map(Value::Int).boxed(),
        ParamType::Bool => any::<bool>().prop_map(Value::Bool).boxed(),
        ParamType::Text => "[ -~]{0,16}".prop_map(Value::Text).boxed(),
        ParamType::Choice { options } => prop::sample::select(options).prop_map(Value::Text).boxed(),
        ParamType::Objects => prop::sample::select(vec!["Mines", "Enemies", "Mines | Friendly_Robots"])
            .prop_map(|s| Value::Text(s.into()))
            .boxed(),
        ParamType::Point => point().prop_map(Value::point).boxed(),
        ParamType::Points => {
            prop::collection::vec(point().prop_map(Value::point), 0..4).prop_map(Value::List).boxed()
        }
        ParamType::Polygons => prop::collection::vec(
            prop::collection::vec(point().prop_map(Value::point), 3..5).prop_map(Value::List),
            0..2,
        )
        .prop_map(Value::List)
        .boxed(),
        ParamType::Constraints => {
            prop::sample::select(vec!["", "ENVIRONMENT:0:SURFACE", "ENVIRONMENT:0:AIR,TARGET_LOCATION_X:2:*"])
                .prop_map(|s| Value::Text(s.into()))
                .boxed()
        }
    }
}

/// The parameters of a primitive: every required one, and a random choice of the others.
fn params_of(kind_is_behavior: bool, name: String) -> BoxedStrategy<(String, Params)> {
    let cat = catalogue();
    let prim = if kind_is_behavior { cat.behavior(&name) } else { cat.trigger(&name) };
    let Some(prim) = prim else { return Just((name, Params::new())).boxed() };
    let specs: Vec<_> = prim.params.clone();
    let strategies: Vec<BoxedStrategy<Option<(String, Value)>>> = specs
        .into_iter()
        .map(|spec| {
            let n = spec.name.clone();
            let v = value_of(&spec.ty);
            if spec.required() {
                v.prop_map(move |v| Some((n.clone(), v))).boxed()
            } else {
                prop::option::of(v.prop_map(move |v| (n.clone(), v))).boxed()
            }
        })
        .collect();
    strategies.prop_map(move |kv| (name.clone(), kv.into_iter().flatten().collect())).boxed()
}

fn behavior() -> BoxedStrategy<(String, Params)> {
    let names: Vec<String> =
        catalogue().behaviors.iter().filter(|b| !b.assemblage).map(|b| b.name.clone()).collect();
    prop::sample::select(names).prop_flat_map(|n| params_of(true, n)).boxed()
}

fn trigger() -> BoxedStrategy<(String, Params)> {
    let names: Vec<String> = catalogue().triggers.iter().map(|t| t.name.clone()).collect();
    prop::sample::select(names).prop_flat_map(|n| params_of(false, n)).boxed()
}

/// A robot's FSA that validates: a chain of states from the start to a Stop, every state
/// reachable and every non-terminal state with a way out, plus extra transitions.
fn fsa() -> impl Strategy<Value = Fsa> {
    (
        prop::collection::vec(behavior(), 1..6),
        prop::collection::vec(trigger(), 6),
        prop::collection::vec((0usize..8, 0usize..8, trigger()), 0..4),
    )
        .prop_map(|(behaviours, chain_triggers, extra)| {
            let mut states: Vec<State> = behaviours
                .into_iter()
                .enumerate()
                .map(|(i, (behavior, params))| State {
                    id: format!("S{i}"),
                    behavior,
                    params,
                    run: None,
                    editor: if i % 2 == 0 {
                        Editor::default()
                    } else {
                        Editor { label: Some(format!("State{i}")), pos: Some([i as i64, 7]), source: None }
                    },
                })
                .collect();
            let n = states.len();
            states.push(State {
                id: "End".into(),
                behavior: "Stop".into(),
                params: Params::new(),
                run: None,
                editor: Editor::default(),
            });
            let mut transitions: Vec<Transition> = Vec::new();
            for (i, (trigger, params)) in chain_triggers.into_iter().take(n).enumerate() {
                let to = if i + 1 < n { format!("S{}", i + 1) } else { "End".to_string() };
                transitions.push(Transition {
                    from: format!("S{i}"),
                    to,
                    trigger,
                    params,
                    editor: Editor::default(),
                });
            }
            for (a, b, (trigger, params)) in extra {
                transitions.push(Transition {
                    from: format!("S{}", a % n),
                    to: format!("S{}", b % n),
                    trigger,
                    params,
                    editor: Editor::default(),
                });
            }
            Fsa {
                name: None,
                start: "S0".into(),
                editor: Editor::default(),
                anchor: None,
                states,
                transitions,
            }
        })
}

fn mission() -> impl Strategy<Value = Mission> {
    (prop::collection::vec(fsa(), 1..4), prop::option::of(1.0f64..50.0)).prop_map(|(fsas, max_velocity)| {
        let mut m = Mission::new("generated");
        if let Some(v) = max_velocity {
            m.globals.insert("MaxVelocity".into(), Value::Float(v));
        }
        m.robots = fsas
            .into_iter()
            .enumerate()
            .map(|(i, fsa)| RobotMission {
                id: format!("robot{i}"),
                actuator: Params::new(),
                editor: Editor::default(),
                fsa,
            })
            .collect();
        m
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn a_valid_mission_survives_toml_and_json(m in mission()) {
        let problems = validate_mission(&m);
        prop_assert!(problems.is_empty(), "the generator made an invalid mission: {:?}", problems);
        let toml = m.to_toml();
        prop_assert_eq!(&Mission::from_toml(&toml).map_err(|e| TestCaseError::fail(format!("{e}\n{toml}")))?, &m);
        prop_assert_eq!(&Mission::from_json(&m.to_json()).unwrap(), &m);
    }
}
