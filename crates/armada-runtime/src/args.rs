//! Typed access to a state's or transition's parameters, with the catalogue's defaults filling
//! in what the mission leaves out. The executor only runs missions that validate, so every
//! value has the type the catalogue gives it.

use crate::geom::Vec2;
use crate::world::ClassSet;
use armada_mission::catalogue::Primitive;
use armada_mission::fsa::Params;
use armada_mission::value::Value;

/// The parameters of one state or transition.
#[derive(Clone, Copy)]
pub struct Args<'a> {
    prim: &'a Primitive,
    params: &'a Params,
}

impl<'a> Args<'a> {
    /// The parameters `params` of primitive `prim`.
    pub fn new(prim: &'a Primitive, params: &'a Params) -> Self {
        Args { prim, params }
    }

    fn get(&self, name: &str) -> Option<&'a Value> {
        self.params.get(name).or_else(|| self.prim.param(name).and_then(|p| p.default.as_ref()))
    }

    /// A number.
    pub fn num(&self, name: &str) -> f64 {
        self.get(name).and_then(Value::as_f64).unwrap_or(0.0)
    }

    /// Text.
    pub fn text(&self, name: &str) -> &'a str {
        self.get(name).and_then(Value::as_str).unwrap_or("")
    }

    /// A map point.
    pub fn point(&self, name: &str) -> Option<Vec2> {
        self.get(name).and_then(Value::as_point).map(Vec2::from_point)
    }

    /// A list of map points.
    pub fn points(&self, name: &str) -> Vec<Vec2> {
        match self.get(name) {
            Some(Value::List(items)) => {
                items.iter().filter_map(Value::as_point).map(Vec2::from_point).collect()
            }
            _ => Vec::new(),
        }
    }

    /// Object classes.
    pub fn classes(&self, name: &str) -> ClassSet {
        match self.get(name) {
            Some(Value::Text(s)) => ClassSet::parse(s),
            Some(Value::List(items)) => {
                let names: Vec<&str> = items.iter().filter_map(Value::as_str).collect();
                ClassSet::of(&names)
            }
            _ => ClassSet::of(&[]),
        }
    }
}
