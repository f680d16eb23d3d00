//! What each sensor sees, and how far: the simulator's sensor model.
//!
//! A robot perceives an object when one of its sensors detects the object's kind within that
//! sensor's range. Friendly robots report their positions to each other by radio, so a robot
//! knows every teammate within its radio's reach.

use armada_mission::team::{Sensor, VehicleType};

/// The kinds of things in the world, as sensors tell them apart.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Kind {
    /// A sea mine (moored or on the bottom).
    Mine,
    /// A vessel on the surface.
    Vessel,
    /// An object on land or on deck: an explosive, a container, a chemical agent.
    Object,
}

/// The range at which `sensor` detects things of `kind`, if it detects them at all.
pub fn range(sensor: Sensor, kind: Kind) -> Option<f64> {
    use Kind::*;
    use Sensor::*;
    match (sensor, kind) {
        (Sonar, Mine) => Some(60.0),
        (Mad, Mine) => Some(30.0),
        (Camera, Mine) | (EoIr, Mine) | (Lidar, Mine) => Some(15.0),
        (Radar, Vessel) => Some(400.0),
        (Sar, Vessel) => Some(500.0),
        (EoIr, Vessel) => Some(250.0),
        (EoEsm, Vessel) => Some(600.0),
        (Ais, Vessel) => Some(1000.0),
        (Camera, Vessel) => Some(120.0),
        (Sonar, Vessel) => Some(150.0),
        (Camera, Object) | (EoIr, Object) => Some(40.0),
        (Lidar, Object) => Some(30.0),
        _ => None,
    }
}

/// How far a robot with these sensors sees things of `kind` (0 if it cannot).
pub fn reach(sensors: &[Sensor], kind: Kind) -> f64 {
    sensors.iter().filter_map(|s| range(*s, kind)).fold(0.0, f64::max)
}

/// How far a robot sees things of `kind` when it has no sensor for them: its crew of
/// cameras-for-driving, enough to not run into them.
pub const NAKED_EYE: f64 = 5.0;

/// How close a robot must be to an object to work on it (pick it up, neutralise it).
pub const REACH: f64 = 12.0;

/// How close a robot must be to destroy a mine in place at once (TerminateObject: a charge or
/// gun fired from a stand-off, as MissionLab's EOD plans do from 20 m).
pub const DESTROY_REACH: f64 = 25.0;

/// Which terrain a vehicle may be on.
pub fn allowed_on_land(v: VehicleType) -> bool {
    matches!(v, VehicleType::Ugv | VehicleType::Uav)
}

/// Whether a vehicle may be on water.
pub fn allowed_on_water(v: VehicleType) -> bool {
    !matches!(v, VehicleType::Ugv)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sonar_finds_mines_and_radar_sees_vessels() {
        assert_eq!(reach(&[Sensor::Sonar], Kind::Mine), 60.0);
        assert_eq!(reach(&[Sensor::Radar], Kind::Mine), 0.0);
        assert_eq!(reach(&[Sensor::Radar, Sensor::Camera], Kind::Vessel), 400.0);
        assert!(!allowed_on_land(VehicleType::Usv) && allowed_on_land(VehicleType::Ugv));
        assert!(!allowed_on_water(VehicleType::Ugv) && allowed_on_water(VehicleType::Uuv));
    }
}
