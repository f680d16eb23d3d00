//! Maps: the mission area, its land and water, and the places and objects on it.
//!
//! Maps come from MissionLab overlays (`.ovl`: `MISSION-AREA W H`, `ORIGIN X Y`,
//! `PP name x y r` places, `OBJECT x y r Movable colour` objects, `--` comments) with land as
//! boxes (MissionLab's `mine_land.txt`: four numbers per box, `x1 y1 x2 y2`, `#` comments) or
//! polygons. Everything that is not land is water.

use armada_mission::error::ParseError;
use armada_mission::error::excerpt;
use armada_runtime::Vec2;
use serde::{Deserialize, Serialize};

/// A named place (MissionLab's `PP`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Place {
    /// Its name (`StartPlace`, `Pier` ...; a trailing `*` marks it hidden in MissionLab).
    pub name: String,
    /// Its centre, in map coordinates.
    pub position: Vec2,
    /// Map units; MissionLab draws the place as a circle this size.
    pub radius: f64,
}

/// An object drawn on the map (MissionLab's `OBJECT`): in sea-mines, the mines.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MapObject {
    /// Its centre, in map coordinates.
    pub position: Vec2,
    /// Map units.
    pub radius: f64,
    /// MissionLab's movable flag (mines are movable objects).
    pub movable: bool,
    /// The colour it is drawn in (MissionLab marks mines orange).
    pub colour: String,
}

/// A region of land.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "shape", rename_all = "snake_case")]
pub enum Land {
    /// An axis-aligned box, covering `min <= p < max` (so a mine exactly on a box's east edge,
    /// as in MissionLab's sea-mines, is in the water beside it).
    Box {
        /// The south-west corner (the smaller x and y).
        min: Vec2,
        /// The north-east corner.
        max: Vec2,
    },
    /// A polygon (its corners in order).
    Polygon {
        /// In order round the polygon, either way; the last joins the first.
        corners: Vec<Vec2>,
    },
}

impl Land {
    /// Whether the point is on this land.
    pub fn contains(&self, p: Vec2) -> bool {
        match self {
            Land::Box { min, max } => p.x >= min.x && p.x < max.x && p.y >= min.y && p.y < max.y,
            Land::Polygon { corners } => {
                // Even-odd rule.
                let mut inside = false;
                let n = corners.len();
                for i in 0..n {
                    let (a, b) = (corners[i], corners[(i + n - 1) % n]);
                    if (a.y > p.y) != (b.y > p.y) && p.x < (b.x - a.x) * (p.y - a.y) / (b.y - a.y) + a.x {
                        inside = !inside;
                    }
                }
                inside
            }
        }
    }

    /// The point of this land's outline nearest `p`, and its distance.
    pub fn nearest_edge(&self, p: Vec2) -> (Vec2, f64) {
        let corners = match self {
            Land::Box { min, max } => {
                vec![*min, Vec2::new(max.x, min.y), *max, Vec2::new(min.x, max.y)]
            }
            Land::Polygon { corners } => corners.clone(),
        };
        let n = corners.len();
        let mut best = (p, f64::INFINITY);
        for i in 0..n {
            let (a, b) = (corners[i], corners[(i + 1) % n]);
            let ab = b - a;
            let t = if ab.dot(ab) > 0.0 { ((p - a).dot(ab) / ab.dot(ab)).clamp(0.0, 1.0) } else { 0.0 };
            let q = a + ab * t;
            let d = q.dist(p);
            if d < best.1 {
                best = (q, d);
            }
        }
        best
    }
}

/// A mission area: the rectangle from `origin` to `origin + (width, height)`, in map units
/// (MissionLab's overlays use metres).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)] // the fields are named for what they hold
pub struct Map {
    /// The overlay's SCENARIO, or the file's name.
    pub name: String,
    pub width: f64,
    pub height: f64,
    pub origin: Vec2,
    pub places: Vec<Place>,
    pub objects: Vec<MapObject>,
    /// Land; the rest is water.
    pub land: Vec<Land>,
}

impl Map {
    /// An open sea of that size.
    pub fn open(name: &str, width: f64, height: f64) -> Map {
        Map {
            name: name.into(),
            width,
            height,
            origin: Vec2::ZERO,
            places: vec![],
            objects: vec![],
            land: vec![],
        }
    }

    /// Whether the point is on land.
    pub fn is_land(&self, p: Vec2) -> bool {
        self.land.iter().any(|l| l.contains(p))
    }

    /// Whether the point is inside the mission area.
    pub fn contains(&self, p: Vec2) -> bool {
        p.x >= self.origin.x
            && p.y >= self.origin.y
            && p.x <= self.origin.x + self.width
            && p.y <= self.origin.y + self.height
    }

    /// The place of that name (ignoring MissionLab's hidden-place `*`).
    pub fn place(&self, name: &str) -> Option<&Place> {
        self.places.iter().find(|p| p.name.trim_end_matches('*') == name.trim_end_matches('*'))
    }
}

fn number(tok: &str, line: usize, col: usize, what: &str) -> Result<f64, ParseError> {
    match tok.parse::<f64>() {
        Ok(x) if x.is_finite() => Ok(x),
        _ => Err(ParseError::new(line, col, format!("expected {what} (a number), found `{}`", excerpt(tok)))),
    }
}

/// The words of a line with their columns; a double-quoted string is one word.
fn words(line: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    let chars: Vec<char> = line.chars().collect();
    let mut i = 0;
    while i < chars.len() {
        if chars[i].is_whitespace() {
            i += 1;
            continue;
        }
        let start = i;
        let mut w = String::new();
        if chars[i] == '"' {
            i += 1;
            while i < chars.len() && chars[i] != '"' {
                w.push(chars[i]);
                i += 1;
            }
            i += 1;
        } else {
            while i < chars.len() && !chars[i].is_whitespace() {
                w.push(chars[i]);
                i += 1;
            }
        }
        out.push((start + 1, w));
    }
    out
}

/// Reads a MissionLab overlay.
pub fn parse_overlay(name: &str, text: &str) -> Result<Map, ParseError> {
    let mut map = Map::open(name, 0.0, 0.0);
    let mut area = false;
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let content = raw.split("--").next().unwrap_or("");
        let w = words(content);
        let Some((col, head)) = w.first() else { continue };
        let arg = |k: usize, what: &str| -> Result<f64, ParseError> {
            match w.get(k) {
                Some((c, t)) => number(t, line, *c, what),
                None => Err(ParseError::new(
                    line,
                    content.trim_end().chars().count() + 1,
                    format!("expected {what} after {head}, found end of line"),
                )),
            }
        };
        match head.as_str() {
            "SCENARIO" => {
                if let Some((_, s)) = w.get(1) {
                    map.name = s.clone();
                }
            }
            "MISSION-AREA" => {
                map.width = arg(1, "the width")?;
                map.height = arg(2, "the height")?;
                area = true;
            }
            "ORIGIN" => map.origin = Vec2::new(arg(1, "x")?, arg(2, "y")?),
            "PP" => {
                let Some((_, pname)) = w.get(1) else {
                    return Err(ParseError::new(
                        line,
                        col + 2,
                        "expected a place name after PP, found end of line",
                    ));
                };
                map.places.push(Place {
                    name: pname.clone(),
                    position: Vec2::new(arg(2, "x")?, arg(3, "y")?),
                    radius: arg(4, "the radius")?,
                });
            }
            "OBJECT" => map.objects.push(MapObject {
                position: Vec2::new(arg(1, "x")?, arg(2, "y")?),
                radius: arg(3, "the radius")?,
                movable: w.get(4).is_some_and(|(_, m)| m == "Movable"),
                colour: w.get(5).map(|(_, c)| c.clone()).unwrap_or_default(),
            }),
            // Drawing and terrain files MissionLab loads beside the overlay, and section titles.
            "SITE" | "LOAD-MAP" | "HEIGHTMAP" | "CONTROL" | "CONTROL-MEASURES" => {}
            other => {
                return Err(ParseError::new(
                    line,
                    *col,
                    format!(
                        "expected an overlay line (SCENARIO, SITE, MISSION-AREA, ORIGIN, PP, OBJECT, LOAD-MAP, HEIGHTMAP), found `{}`",
                        excerpt(other)
                    ),
                ));
            }
        }
    }
    if !area {
        return Err(ParseError::new(1, 1, "expected a MISSION-AREA line giving the map's size, found none"));
    }
    Ok(map)
}

/// Reads land boxes: four numbers per box (`x1 y1 x2 y2`), in any layout, `#` comments.
pub fn parse_land_boxes(text: &str) -> Result<Vec<Land>, ParseError> {
    let mut nums: Vec<(f64, usize, usize)> = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let content = raw.split('#').next().unwrap_or("");
        for (col, w) in words(content) {
            nums.push((number(&w, i + 1, col, "a box coordinate")?, i + 1, col));
        }
    }
    if nums.len() % 4 != 0 {
        let (_, l, c) = nums[nums.len() - nums.len() % 4];
        return Err(ParseError::new(
            l,
            c,
            format!(
                "expected boxes of four numbers (x1 y1 x2 y2), found {} numbers left over",
                nums.len() % 4
            ),
        ));
    }
    Ok(nums
        .chunks(4)
        .map(|c| Land::Box {
            min: Vec2::new(c[0].0.min(c[2].0), c[1].0.min(c[3].0)),
            max: Vec2::new(c[0].0.max(c[2].0), c[1].0.max(c[3].0)),
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    const SEA_MINES: &str = include_str!("../../../../shared/missionlab/sea-mines.ovl");
    const SHORE: &str = include_str!("../../../../shared/missionlab/shore.ovl");
    const LAND: &str = include_str!("../../../../shared/missionlab/mine_land.txt");

    #[test]
    fn the_sea_mines_overlay_has_its_nine_mines() {
        let m = parse_overlay("sea-mines", SEA_MINES).unwrap();
        assert_eq!((m.width, m.height), (900.0, 750.0));
        assert_eq!(m.name, "Naval Mission");
        assert_eq!(m.objects.len(), 9, "the commented-out mines stay out");
        assert_eq!(m.objects[0].position, Vec2::new(790.0, 249.0));
        assert!(m.objects.iter().all(|o| o.colour == "orange" && o.movable));
        assert_eq!(m.place("StartPlace").unwrap().position, Vec2::new(605.0, 85.0));
    }

    #[test]
    fn the_shore_overlay_has_its_places() {
        let m = parse_overlay("shore", SHORE).unwrap();
        assert_eq!((m.width, m.height), (800.0, 800.0));
        assert_eq!(m.place("Pier").unwrap().position, Vec2::new(555.5, 296.0));
        assert_eq!(m.place("EnemyStartPlace").unwrap().position, Vec2::new(607.0, 22.0));
        assert_eq!(m.objects.len(), 1);
    }

    #[test]
    fn the_land_boxes_read_in_missionlab_layout() {
        let land = parse_land_boxes(LAND).unwrap();
        assert_eq!(land.len(), 4);
        assert_eq!(land[0], Land::Box { min: Vec2::new(0.0, 93.0), max: Vec2::new(350.0, 430.0) });
        let m = Map { land, ..Map::open("x", 900.0, 600.0) };
        assert!(m.is_land(Vec2::new(100.0, 200.0)));
        assert!(!m.is_land(Vec2::new(605.0, 85.0)), "the start place is at sea");
    }

    #[test]
    fn polygons_contain_by_the_even_odd_rule() {
        let l =
            Land::Polygon { corners: vec![Vec2::new(0.0, 0.0), Vec2::new(10.0, 0.0), Vec2::new(0.0, 10.0)] };
        assert!(l.contains(Vec2::new(2.0, 2.0)));
        assert!(!l.contains(Vec2::new(8.0, 8.0)));
        let (q, d) = l.nearest_edge(Vec2::new(5.0, -3.0));
        assert_eq!((q, d), (Vec2::new(5.0, 0.0), 3.0));
    }

    #[test]
    fn bad_overlays_say_where() {
        assert_eq!(
            parse_overlay("x", "MISSION-AREA 10\n").unwrap_err().to_string(),
            "1:16: expected the height after MISSION-AREA, found end of line"
        );
        assert_eq!(
            parse_overlay("x", "MISSION-AREA 10 10\nPP a 1 b 2\n").unwrap_err().to_string(),
            "2:8: expected y (a number), found `b`"
        );
        assert_eq!(
            parse_overlay("x", "SITE \"x\"\n").unwrap_err().to_string(),
            "1:1: expected a MISSION-AREA line giving the map's size, found none"
        );
        assert_eq!(
            parse_land_boxes("1 2 3\n").unwrap_err().to_string(),
            "1:1: expected boxes of four numbers (x1 y1 x2 y2), found 3 numbers left over"
        );
    }
}
