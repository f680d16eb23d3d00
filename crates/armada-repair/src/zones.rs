//! Zones robots must keep out of: the request's NoFlyZone (aircraft) and NoCommZone (every
//! robot: its radio would be cut off), and zones an operator names in a complaint.

use armada_mission::plan::Plan;
use armada_mission::request::FeatureValue;
use armada_mission::team::VehicleType;
use armada_runtime::Vec2;
use serde::Serialize;

/// What a zone forbids.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ZoneKind {
    /// No aircraft may enter (the request's NoFlyZone).
    NoFly,
    /// No robot should enter: its radio would be cut off (NoCommZone).
    NoComm,
    /// No robot may enter (an operator's complaint).
    Forbidden,
}

impl ZoneKind {
    /// Whether a vehicle must keep out.
    pub fn applies_to(self, vehicle: VehicleType) -> bool {
        match self {
            ZoneKind::NoFly => vehicle == VehicleType::Uav,
            ZoneKind::NoComm | ZoneKind::Forbidden => true,
        }
    }

    /// In words: "no-fly zone".
    pub fn describe(self) -> &'static str {
        match self {
            ZoneKind::NoFly => "no-fly zone",
            ZoneKind::NoComm => "no-comm zone",
            ZoneKind::Forbidden => "forbidden zone",
        }
    }
}

/// A zone: a polygon.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Zone {
    /// What it forbids.
    pub kind: ZoneKind,
    /// Which of its kind, from 1.
    pub number: usize,
    /// Its corners, in order.
    pub corners: Vec<Vec2>,
}

impl Zone {
    /// Whether the point is inside (even-odd rule).
    pub fn contains(&self, p: Vec2) -> bool {
        let c = &self.corners;
        let mut inside = false;
        let mut j = c.len().wrapping_sub(1);
        for i in 0..c.len() {
            let (a, b) = (c[i], c[j]);
            if (a.y > p.y) != (b.y > p.y) && p.x < (b.x - a.x) * (p.y - a.y) / (b.y - a.y) + a.x {
                inside = !inside;
            }
            j = i;
        }
        inside
    }

    /// The corners of its bounding box, moved out by `margin`.
    pub fn around(&self, margin: f64) -> [Vec2; 4] {
        let (mut lo, mut hi) =
            (Vec2::new(f64::INFINITY, f64::INFINITY), Vec2::new(f64::NEG_INFINITY, f64::NEG_INFINITY));
        for q in &self.corners {
            lo = Vec2::new(lo.x.min(q.x), lo.y.min(q.y));
            hi = Vec2::new(hi.x.max(q.x), hi.y.max(q.y));
        }
        [
            Vec2::new(lo.x - margin, lo.y - margin),
            Vec2::new(hi.x + margin, lo.y - margin),
            Vec2::new(hi.x + margin, hi.y + margin),
            Vec2::new(lo.x - margin, hi.y + margin),
        ]
    }

    /// Whether the segment from `a` to `b` passes through it (sampled every map unit or so).
    pub fn crosses(&self, a: Vec2, b: Vec2) -> bool {
        let n = (a.dist(b).ceil() as usize).clamp(1, 10_000);
        (0..=n).any(|k| self.contains(a + (b - a) * (k as f64 / n as f64)))
    }
}

/// The zones of a plan's request.
pub fn of_plan(plan: &Plan) -> Vec<Zone> {
    let mut out = Vec::new();
    let Some(request) = &plan.request else { return out };
    for (name, kind) in [("NoFlyZone", ZoneKind::NoFly), ("NoCommZone", ZoneKind::NoComm)] {
        if let Some(FeatureValue::Polygons { polygons, .. }) = request.global(name).map(|f| &f.value) {
            for (k, poly) in polygons.iter().filter(|p| p.len() >= 3).enumerate() {
                out.push(Zone {
                    kind,
                    number: k + 1,
                    corners: poly.iter().map(|p| Vec2::from_point(*p)).collect(),
                });
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_square_holds_its_inside_and_a_segment_through_it_crosses() {
        let z = Zone {
            kind: ZoneKind::NoFly,
            number: 1,
            corners: vec![
                Vec2::new(0.0, 0.0),
                Vec2::new(10.0, 0.0),
                Vec2::new(10.0, 10.0),
                Vec2::new(0.0, 10.0),
            ],
        };
        assert!(z.contains(Vec2::new(5.0, 5.0)) && !z.contains(Vec2::new(15.0, 5.0)));
        assert!(z.crosses(Vec2::new(-5.0, 5.0), Vec2::new(15.0, 5.0)));
        assert!(!z.crosses(Vec2::new(-5.0, 15.0), Vec2::new(15.0, 15.0)));
        assert_eq!(z.around(1.0)[2], Vec2::new(11.0, 11.0));
        assert!(
            ZoneKind::NoFly.applies_to(VehicleType::Uav) && !ZoneKind::NoFly.applies_to(VehicleType::Usv)
        );
    }
}
