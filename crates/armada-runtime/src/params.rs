//! A state's or transition's parameters resolved once, when the FSA is compiled: numbers into
//! an array indexed by [`P`], object classes into a [`ClassSet`], points and areas into
//! vectors. The catalogue's defaults fill in what the mission leaves out. The executor only
//! compiles missions that validate, so every value has the type the catalogue gives it.

use crate::geom::Vec2;
use crate::world::ClassSet;
use armada_mission::catalogue::Primitive;
use armada_mission::fsa::Params;
use armada_mission::value::Value;

/// The numeric parameters the runtime reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(usize)]
pub enum P {
    /// `Goal_Tolerance`.
    GoalTolerance,
    /// `lane_spacing`.
    LaneSpacing,
    /// `radius`.
    Radius,
    /// `Distance`.
    Distance,
    /// `Delay`.
    Delay,
    /// `heading`.
    Heading,
    /// `stand_off`.
    StandOff,
    /// `fuel_fraction`.
    FuelFraction,
    /// `duration`.
    Duration,
    /// `move_to_location_gain`.
    MoveToLocationGain,
    /// `move_to_object_gain`.
    MoveToObjectGain,
    /// `move_away_object_gain`.
    MoveAwayObjectGain,
    /// `move_forward_gain`.
    MoveForwardGain,
    /// `intercept_gain`.
    InterceptGain,
    /// `follow_gain`.
    FollowGain,
    /// `survey_gain`.
    SurveyGain,
    /// `avoid_obstacle_gain`.
    AvoidObstacleGain,
    /// `avoid_obstacle_sphere`.
    AvoidObstacleSphere,
    /// `avoid_obstacle_safety_margin`.
    AvoidObstacleSafetyMargin,
    /// `avoid_objects_sphere`.
    AvoidObjectsSphere,
    /// `avoid_objects_safety_margin`.
    AvoidObjectsSafetyMargin,
    /// `wander_gain`.
    WanderGain,
    /// `wander_persistence`.
    WanderPersistence,
    /// `awarded_bid`.
    AwardedBid,
}

const NUMERIC: [(P, &str); 24] = [
    (P::GoalTolerance, "Goal_Tolerance"),
    (P::LaneSpacing, "lane_spacing"),
    (P::Radius, "radius"),
    (P::Distance, "Distance"),
    (P::Delay, "Delay"),
    (P::Heading, "heading"),
    (P::StandOff, "stand_off"),
    (P::FuelFraction, "fuel_fraction"),
    (P::Duration, "duration"),
    (P::MoveToLocationGain, "move_to_location_gain"),
    (P::MoveToObjectGain, "move_to_object_gain"),
    (P::MoveAwayObjectGain, "move_away_object_gain"),
    (P::MoveForwardGain, "move_forward_gain"),
    (P::InterceptGain, "intercept_gain"),
    (P::FollowGain, "follow_gain"),
    (P::SurveyGain, "survey_gain"),
    (P::AvoidObstacleGain, "avoid_obstacle_gain"),
    (P::AvoidObstacleSphere, "avoid_obstacle_sphere"),
    (P::AvoidObstacleSafetyMargin, "avoid_obstacle_safety_margin"),
    (P::AvoidObjectsSphere, "avoid_objects_sphere"),
    (P::AvoidObjectsSafetyMargin, "avoid_objects_safety_margin"),
    (P::WanderGain, "wander_gain"),
    (P::WanderPersistence, "wander_persistence"),
    (P::AwardedBid, "awarded_bid"),
];

/// The parameters of one state or transition, resolved.
#[derive(Debug, Clone, Default)]
pub struct Resolved {
    nums: [f64; NUMERIC.len()],
    /// The object classes it acts on or watches (`Objects`, `Object` or `Targets`).
    pub objects: ClassSet,
    /// Its point (`Goal_Location`, or a loiter's `Center`), if it takes one.
    pub point: Option<Vec2>,
    /// Its area or path (`Area`, `Waypoints`).
    pub area: Vec<Vec2>,
    /// Every parameter by name, defaults included, for the rarely read text ones.
    all: Params,
}

impl Resolved {
    /// Resolves `params` of primitive `prim`.
    pub fn new(prim: &Primitive, params: &Params) -> Resolved {
        let mut all = Params::new();
        for spec in &prim.params {
            if let Some(v) = params.get(&spec.name).or(spec.default.as_ref()) {
                all.insert(spec.name.clone(), v.clone());
            }
        }
        let mut nums = [0.0; NUMERIC.len()];
        for (p, name) in NUMERIC {
            nums[p as usize] = all.get(name).and_then(Value::as_f64).unwrap_or(0.0);
        }
        let objects = ["Objects", "Object", "Targets"]
            .iter()
            .find_map(|k| all.get(*k))
            .map(|v| match v {
                Value::Text(s) => ClassSet::parse(s),
                Value::List(items) => {
                    ClassSet::of(&items.iter().filter_map(Value::as_str).collect::<Vec<_>>())
                }
                _ => ClassSet::default(),
            })
            .unwrap_or_default();
        let point = ["Goal_Location", "Center"]
            .iter()
            .find_map(|k| all.get(*k))
            .and_then(Value::as_point)
            .map(Vec2::from_point);
        let area = match ["Area", "Waypoints"].iter().find_map(|k| all.get(*k)) {
            Some(Value::List(items)) => {
                items.iter().filter_map(Value::as_point).map(Vec2::from_point).collect()
            }
            _ => Vec::new(),
        };
        Resolved { nums, objects, point, area, all }
    }

    /// A number.
    pub fn num(&self, p: P) -> f64 {
        self.nums[p as usize]
    }

    /// A text parameter (empty if it has none).
    pub fn text(&self, name: &str) -> &str {
        self.all.get(name).and_then(Value::as_str).unwrap_or("")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use armada_mission::catalogue::catalogue;

    #[test]
    fn defaults_fill_in_and_given_values_win() {
        let prim = catalogue().behavior("Intercept").unwrap();
        let params: Params = [("intercept_gain".to_string(), Value::Int(2))].into();
        let r = Resolved::new(prim, &params);
        assert_eq!(r.num(P::InterceptGain), 2.0);
        assert_eq!(r.num(P::AvoidObstacleGain), 0.5, "Intercept's own default");
        assert!(r.objects.matches("Enemy"));
        assert_eq!(r.text("notify_message"), "");
    }

    #[test]
    fn every_numeric_name_is_a_catalogue_parameter() {
        let cat = catalogue();
        for (_, name) in NUMERIC {
            assert!(
                cat.behaviors.iter().chain(&cat.triggers).any(|p| p.param(name).is_some()),
                "{name} is not in the catalogue"
            );
        }
    }
}
