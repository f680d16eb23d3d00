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
    /// `Goal_Tolerance`: how near a goal or waypoint counts as reached (map units).
    GoalTolerance,
    /// `lane_spacing`: the distance between a survey's lanes (map units).
    LaneSpacing,
    /// `radius`: a loiter circle's radius (map units).
    Radius,
    /// `Distance`: the distance a Near, AwayFrom, MovedDistance or NoProgress trigger decides on
    /// (map units).
    Distance,
    /// `Delay`: a Wait's wait, or how far back a NoProgress looks (seconds).
    Delay,
    /// `heading`: a MoveAhead's compass heading (degrees, 0 north, clockwise).
    Heading,
    /// `stand_off`: the gap a Follow or StayWith keeps (map units, before Aggressiveness).
    StandOff,
    /// `fuel_fraction`: the fraction of a full tank at or below which FuelLow holds.
    FuelFraction,
    /// `duration`: how long a Neutralize takes (seconds).
    Duration,
    /// `move_to_location_gain`: the weight of the goal-seeking schema (GoTo, FollowWaypoints,
    /// Loiter).
    MoveToLocationGain,
    /// `move_to_object_gain`: the weight of MoveToward's schema.
    MoveToObjectGain,
    /// `move_away_object_gain`: the weight of MoveAway's schema.
    MoveAwayObjectGain,
    /// `move_forward_gain`: the weight of MoveForward's and MoveAhead's schema.
    MoveForwardGain,
    /// `intercept_gain`: the weight of Intercept's schema.
    InterceptGain,
    /// `follow_gain`: the weight of Follow's and StayWith's schema.
    FollowGain,
    /// `survey_gain`: the weight of Survey's lane-following schema.
    SurveyGain,
    /// `avoid_obstacle_gain`: the weight of obstacle avoidance (before Aggressiveness).
    AvoidObstacleGain,
    /// `avoid_obstacle_sphere`: how near an obstacle's surface repels (map units).
    AvoidObstacleSphere,
    /// `avoid_obstacle_safety_margin`: how near an obstacle's surface repulsion is greatest
    /// (map units).
    AvoidObstacleSafetyMargin,
    /// `avoid_objects_sphere`: how near MoveAway's objects repel (map units, before
    /// Aggressiveness).
    AvoidObjectsSphere,
    /// `avoid_objects_safety_margin`: how near MoveAway's objects repulsion is greatest (map
    /// units).
    AvoidObjectsSafetyMargin,
    /// `wander_gain`: the weight of the wander schema; 0 draws nothing from the generator.
    WanderGain,
    /// `wander_persistence`: how long a wander direction is held (seconds, at least a tick).
    WanderPersistence,
    /// `awarded_bid`: a hybrid plan's pre-mission winning bid (in (0, 1]; else taken as 1).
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
    /// Resolves the parameters a mission gives a state or transition of primitive `prim`,
    /// filling in the catalogue's defaults.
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

    /// The number parameter `p`: the mission's value, else the catalogue's default, else 0
    /// (for a parameter the primitive does not take).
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
