//! Fault kinds as scenarios, the command line and the API name them (`drive`, `radio`,
//! `fuel_leak`, `sensor:SONAR`, `killed`), read and written.

use armada_mission::team::Sensor;
use armada_runtime::world::Fault;

/// A fault kind that is none of the kinds a fault can be.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "expected a fault kind drive, radio, fuel_leak, sensor:NAME (a sensor such as SONAR) or killed, found \"{found}\""
)]
pub struct UnknownFault {
    /// The kind as written.
    pub found: String,
}

/// What a fault does to a robot.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum FaultKind {
    /// A fault the robot perceives and goes on with (it may renege on its task).
    Robot(Fault),
    /// The robot is destroyed (`killed`): it is lost at once, and its liveliness goes, which
    /// every running robot learns (a lost runtime leader is succeeded). Scheduled only: a
    /// random fault never kills.
    Killed,
}

/// A fault's kind from its name. A sensor fault must name a sensor armada knows.
pub fn parse_fault(kind: &str) -> Result<FaultKind, UnknownFault> {
    let robot = |f| Ok(FaultKind::Robot(f));
    match kind {
        "drive" => robot(Fault::Drive),
        "radio" => robot(Fault::Radio),
        "fuel_leak" => robot(Fault::FuelLeak),
        "killed" => Ok(FaultKind::Killed),
        k => match k.strip_prefix("sensor:") {
            Some(s) if Sensor::from_name(s).is_some() => robot(Fault::Sensor(s.to_string())),
            _ => Err(UnknownFault { found: k.to_string() }),
        },
    }
}

/// The name [`parse_fault`] reads back.
pub fn fault_name(f: &Fault) -> String {
    match f {
        Fault::Drive => "drive".into(),
        Fault::Radio => "radio".into(),
        Fault::FuelLeak => "fuel_leak".into(),
        Fault::Sensor(s) => format!("sensor:{s}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_fault_reads_back_its_name() {
        for f in [Fault::Drive, Fault::Radio, Fault::FuelLeak, Fault::Sensor("SONAR".into())] {
            assert_eq!(parse_fault(&fault_name(&f)), Ok(FaultKind::Robot(f)));
        }
        assert_eq!(parse_fault("killed"), Ok(FaultKind::Killed));
    }

    #[test]
    fn a_sensor_fault_must_name_a_known_sensor() {
        let e = parse_fault("sensor:LASER").unwrap_err();
        assert_eq!(
            e.to_string(),
            "expected a fault kind drive, radio, fuel_leak, sensor:NAME (a sensor such as SONAR) or killed, found \"sensor:LASER\""
        );
        assert!(parse_fault("engine").is_err());
    }
}
