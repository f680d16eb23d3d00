//! The case index and retrieval: MissionLab's memory manager, a decision tree (the paper's
//! Fig. 9) over the library's cases.
//!
//! **The tree.** Each level branches on one feature of [`features::LEVELS`], in priority order
//! (task type, mission type, environment, stealth, robot count, sensors ...); a branch is a
//! value (or "any", or "the case does not say"), and the cases sit at the leaves (a leaf holds
//! up to [`BUCKET`] cases, which may differ in the levels below it and in features that are no
//! level). A case kind has several roots, one per group of cases whose scores are bounded
//! alike: the cases with weights of their own apart from the rest, and each apart by rating
//! band. Beside that forest stands a second over the same cases that starts at the second
//! level, for queries that ask no task type or one no case has (the first forest's branches on
//! the task type would then all look alike, and the walk would go down each of them).
//!
//! **Similarity.** For a query asking features `Q`, a case's similarity is
//! `sum(w_f * s_f) / sum(w_f)` over `f` in `Q`, where `w_f` is the case's weight of `f` and
//! `s_f` is 1 for equal symbols, [`ANY_SIMILARITY`] for a case value of "any", 0 for different
//! symbols or a feature the case does not have, and `1 - |a - b| / span` for numbers. Its **score** is the
//! similarity times its rating's factor ([`Rating::factor`]), rounded to [`SCORE_QUANTUM`] so
//! that equal scores are exactly equal. Results are ranked by score, then by id, so retrieval
//! is deterministic.
//!
//! **The walk.** Every subtree carries an upper bound on the scores of its cases (from
//! summaries of the values its cases have at each level, their least weights, their greatest
//! weight excess and their best rating factor) and its smallest id. Retrieval walks the trees
//! best first: it keeps a frontier of subtrees ordered by bound, then smallest id, and always
//! enters the most promising one, so it goes first down the branches whose values the query
//! asks for; where no branch has that value it goes to the nearest ones (the closest number,
//! the branch whose best case can score highest), so a close case is found where no exact one
//! exists (locality). The children of a node that all miss the symbol the query asks at its
//! level wait in the frontier as one entry, bounded by their parent's summaries, and are
//! bounded one by one only if it comes to them. A subtree that can neither beat the N-th score
//! found nor tie it with a smaller id is never entered, and the walk ends when the best of the
//! frontier is such a subtree. The answer is therefore exactly the top N of a linear scan over
//! all cases ([`CaseIndex::retrieve_by_scan`]), only faster.
//!
//! Pure: no IO, no clock. The tree is rebuilt (lazily, on the next query) after a change.

use crate::case::{Case, CaseKind, IndexValue, Rating};
use crate::features;
use crate::query::Query;
use serde::Serialize;
use std::cmp::{Ordering, Reverse};
use std::collections::{BTreeMap, BinaryHeap};
use std::sync::OnceLock;

/// The most cases a leaf holds before the tree branches further.
pub const BUCKET: usize = 4;

/// Scores are whole multiples of this: rounding them makes ties exact, so the tree walk and
/// the scan break them the same way (by id).
pub const SCORE_QUANTUM: f64 = 1e-9;

/// Slack added to a bound before rounding, far above the rounding error of computing it and
/// far below [`SCORE_QUANTUM`].
const SLACK: f64 = 1e-12;

fn quantize(x: f64) -> u64 {
    (x.max(0.0) / SCORE_QUANTUM).round() as u64
}

/// For bounds: `floor(x / SCORE_QUANTUM + 0.5)`, computed without the library call `round`
/// makes and without a division. It is at least [`quantize`] of any number up to
/// `x - SLACK` (its rounding errors are far below `SLACK`), and at most one quantum above
/// [`quantize`] of `x`.
fn quantize_up(x: f64) -> u64 {
    // Times the quantum's reciprocal rather than over the quantum: the two differ by a
    // rounding error, which the bounds' `SLACK` covers many times over.
    (x.max(0.0) * (1.0 / SCORE_QUANTUM) + 0.5) as u64
}

/// The similarity of a case value "any" to whatever is asked: a little below an exact match,
/// so that of two cases alike in all else the one made for the value asked ranks first.
pub const ANY_SIMILARITY: f64 = 0.95;

/// What the index knows of a case: enough to retrieve it, not its FSA.
#[derive(Debug, Clone, PartialEq)]
pub struct IndexEntry {
    /// The case's id.
    pub id: String,
    /// What the case does, in a line (the case's name).
    pub name: String,
    /// What the case is for: retrieval asks for one kind or any.
    pub kind: CaseKind,
    /// The features the tree files the case under, feature name to value.
    pub index: BTreeMap<String, IndexValue>,
    /// Its own feature weights.
    pub weights: BTreeMap<String, f64>,
    /// The operator's rating, whose factor scales the case's score.
    pub rating: Rating,
}

impl From<&Case> for IndexEntry {
    fn from(c: &Case) -> Self {
        IndexEntry {
            id: c.id.clone(),
            name: c.name.clone(),
            kind: c.kind,
            index: c.index.clone(),
            weights: c.weights.clone(),
            rating: c.rating,
        }
    }
}

/// An index value borrowed from where it was read: what [`CaseIndex::insert_parts`] takes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum ValueRef<'a> {
    /// `*`.
    Any,
    /// A symbol, compared for equality.
    Symbol(&'a str),
    /// A number, compared by distance.
    Number(f64),
}

impl<'a> ValueRef<'a> {
    /// The borrowed form of a value.
    pub(crate) fn of(v: &'a IndexValue) -> ValueRef<'a> {
        match v {
            IndexValue::Any => ValueRef::Any,
            IndexValue::Symbol(s) => ValueRef::Symbol(s),
            IndexValue::Number(x) => ValueRef::Number(*x),
        }
    }
}

/// A feature of a result: what was asked, what the case has, how similar they are.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FeatureMatch {
    /// The feature's name, as the vocabulary spells it (`ENVIRONMENT`).
    pub feature: String,
    /// The value asked for.
    pub asked: String,
    /// The case's value; none when the case does not say.
    pub found: Option<String>,
    /// From 0 to 1.
    pub similarity: f64,
    /// The feature's weight in this case.
    pub weight: f64,
}

/// How the walk reached a result.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "branch", rename_all = "snake_case")]
pub enum Branch {
    /// Along the query's values all the way: every feature asked matched.
    Exact,
    /// The walk left the query's values at this feature (the first, in the tree's priority
    /// order, that did not match) and took the nearest branch.
    Nearest {
        /// The feature at which the walk first took a branch other than the value asked.
        at: String,
    },
}

/// How big the decision tree is, both forests together.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TreeSize {
    /// Every node, inner and leaf.
    pub nodes: usize,
    /// The nodes without children, which hold the cases.
    pub leaves: usize,
}

/// One retrieved case.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Match {
    /// Its place in the ranking, from 1.
    pub rank: usize,
    /// The case's id.
    pub case_id: String,
    /// What the case does, in a line.
    pub name: String,
    /// What the case is for (task, runtime bidder or leader).
    pub kind: CaseKind,
    /// Similarity times the rating's factor: what the ranking orders by.
    pub score: f64,
    /// The weighted similarity, from 0 to 1.
    pub similarity: f64,
    /// The case's rating.
    pub rating: Rating,
    /// How the walk reached it.
    #[serde(flatten)]
    pub branch: Branch,
    /// The features asked that it matches (equal, or "any").
    pub matched: Vec<FeatureMatch>,
    /// The features asked that it does not match, or only partly.
    pub unmatched: Vec<FeatureMatch>,
}

// --- Interned, compact case data ----------------------------------------------------------

/// A value as the index holds it.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Val {
    /// The case does not have the feature.
    Absent,
    Any,
    Num(f64),
    Sym(u32),
}

impl Val {
    /// A 66-bit key in the order the tree sorts values: not there, any, numbers (by
    /// `f64::total_cmp`: their bits mapped so that unsigned order is its order), symbols (by
    /// id). Equal keys, equal values.
    fn order_key(&self) -> u128 {
        let (tag, payload) = match *self {
            Val::Absent => (0u128, 0u64),
            Val::Any => (1, 0),
            Val::Num(x) => {
                // `f64::total_cmp` compares these bits as signed integers; flipping the sign
                // bit makes that the unsigned order.
                let bits = x.to_bits() as i64;
                let ordered = bits ^ ((((bits >> 63) as u64) >> 1) as i64);
                (2, (ordered as u64) ^ (1 << 63))
            }
            Val::Sym(s) => (3, u64::from(s)),
        };
        tag << 64 | u128::from(payload)
    }
}

/// A query value as the index holds it.
#[derive(Debug, Clone, Copy)]
enum QVal {
    Num(f64),
    /// A symbol; none when no case has it (it can then match only "any").
    Sym(Option<u32>),
}

#[derive(Debug, Clone)]
struct Entry {
    id: String,
    name: String,
    kind: CaseKind,
    /// Sorted by feature id.
    vals: Box<[(u16, Val)]>,
    /// Sorted by feature id; usually empty.
    weights: Box<[(u16, f64)]>,
    rating: Rating,
    /// `rating.factor()`.
    factor: f64,
    /// How far its weights exceed the defaults, summed: bounds its total weight.
    excess: f64,
}

impl Entry {
    fn val(&self, fid: u16) -> Val {
        match self.vals.binary_search_by_key(&fid, |(f, _)| *f) {
            Ok(i) => self.vals[i].1,
            Err(_) => Val::Absent,
        }
    }

    fn weight(&self, fid: u16, default: f64) -> f64 {
        if self.weights.is_empty() {
            return default;
        }
        match self.weights.binary_search_by_key(&fid, |(f, _)| *f) {
            Ok(i) => self.weights[i].1,
            Err(_) => default,
        }
    }
}

/// One feature of a compiled query.
#[derive(Debug, Clone)]
struct QFeature {
    name: String,
    /// The value asked, as text.
    asked: String,
    /// None when no case has the feature.
    fid: Option<u16>,
    val: QVal,
    span: Option<f64>,
    default_w: f64,
    /// Its place in [`features::LEVELS`], for ordering explanations.
    order: usize,
}

#[derive(Debug, Clone)]
struct CQuery {
    kind: Option<CaseKind>,
    features: Vec<QFeature>,
    /// The query's features that are tree levels: (level, index into `features`).
    levels: Vec<(usize, usize)>,
    /// The sum of the default weights of the features asked.
    w_default: f64,
    /// Its reciprocal (0 when it is 0).
    inv_w_default: f64,
    /// Whether every feature asked is a tree level (then a case with no weights of its own
    /// scores from its leaf's copy of its level values: [`score_levels`]).
    all_levels: bool,
    /// Whether the query asks the first level's feature (the task type) a value some case
    /// has, so that the tree's first branching tells cases apart.
    first_level_tells: bool,
}

fn similarity(q: &QFeature, v: Val) -> f64 {
    match (v, q.val) {
        (Val::Absent, _) => 0.0,
        (Val::Any, _) => ANY_SIMILARITY,
        (Val::Num(x), QVal::Num(y)) => features::number_similarity(q.span, x, y),
        (Val::Sym(a), QVal::Sym(Some(b))) => f64::from(u8::from(a == b)),
        _ => 0.0,
    }
}

/// How a case scores against a query.
#[derive(Debug, Clone, Copy)]
struct Scored {
    /// The weighted similarity, from 0 to 1.
    similarity: f64,
    /// Similarity times the rating's factor, in units of [`SCORE_QUANTUM`]: what ranks.
    quanta: u64,
}

/// Similarity and score of an entry: the one function both the tree and the scan use.
fn score(q: &CQuery, e: &Entry) -> Scored {
    let (mut num, mut den) = (0.0, 0.0);
    for f in &q.features {
        let (w, s) = match f.fid {
            Some(fid) => (e.weight(fid, f.default_w), similarity(f, e.val(fid))),
            None => (f.default_w, 0.0),
        };
        num += w * s;
        den += w;
    }
    let similarity = if den > 0.0 { num / den } else { 1.0 };
    Scored { similarity, quanta: quantize(similarity * e.factor) }
}

/// [`score`]'s score of a case with no weights of its own, from its values of the tree's
/// levels (`vals`, one per level) and its rating factor, for a query whose features are all
/// levels: the same terms summed in the same order, so the same score to the bit.
fn score_levels(q: &CQuery, vals: &[Val], factor: f64) -> u64 {
    let (mut num, mut den) = (0.0, 0.0);
    for f in &q.features {
        let w = f.default_w;
        num += w * similarity(f, vals[f.order]);
        den += w;
    }
    let sim = if den > 0.0 { num / den } else { 1.0 };
    quantize(sim * factor)
}

// --- The tree -----------------------------------------------------------------------------

#[derive(Debug, Clone)]
struct Node {
    /// The level its children branch on (for a leaf: the level below the last decided).
    level: u8,
    first_child: u32,
    n_children: u32,
    /// A leaf's cases: `leaf_cases[first_case..first_case + n_cases]`.
    first_case: u32,
    n_cases: u32,
    /// The greatest weight excess over the subtree's cases.
    max_excess: f64,
    /// The greatest rating factor over the subtree's cases.
    max_factor: f64,
    /// The smallest id rank over the subtree's cases.
    min_rank: u32,
    /// Whether some case of the subtree has weights of its own (else every case weighs
    /// every feature at its default).
    own_weights: bool,
}

#[derive(Debug, Default)]
struct Tree {
    nodes: Vec<Node>,
    /// Slab positions of the leaves' cases.
    leaf_cases: Vec<u32>,
    /// For each of `leaf_cases`, its values of the levels (one per level), its rating factor
    /// and whether it has weights of its own: what scoring it most often needs, side by side
    /// in leaf order rather than scattered over the slab.
    leaf_vals: Vec<Val>,
    leaf_factor: Vec<f64>,
    leaf_own_weights: Vec<bool>,
    /// The roots of each kind's trees.
    roots: Vec<(CaseKind, u32)>,
    /// The roots of a second forest over the same cases that does not branch on the first
    /// level (the task type): for a query that asks no task type, or one no case has, the
    /// first forest's branches there are all alike, and it would walk down each of them.
    roots_past_first: Vec<(CaseKind, u32)>,
    /// The feature id of each level (none when no case has it).
    level_fids: Vec<Option<u16>>,
    /// A slab position's rank in id order.
    rank: Vec<u32>,
    /// For each node, for each level, which values its cases have there: only while the tree
    /// is built; it keeps them packed in `masks`, `ranges` and `min_w`.
    summaries: Vec<Summary>,
    /// For each node, the value of its branch (its parent's level's value for all its cases;
    /// "not there" for a root).
    branches: Vec<Val>,
    /// The summaries' masks, laid out the same way: all that most bounds read, packed so that
    /// a node's fit in two cache lines.
    masks: Vec<u64>,
    /// The summaries' least weights, laid out the same way (read only for nodes with cases
    /// that have weights of their own).
    min_w: Vec<f64>,
    /// The levels where some case has a number, and for each node the least and greatest
    /// number there (`ranges[node * numeric_levels.len() + k]` for `numeric_levels[k]`):
    /// the summaries' ranges packed as the masks are.
    numeric_levels: Vec<usize>,
    /// The place in `numeric_levels` of each level that is there.
    numeric_slot: Vec<Option<usize>>,
    ranges: Vec<(f64, f64)>,
}

/// Which values of one feature the cases of a subtree have: what bounds how well any of them
/// can match a query there.
#[derive(Debug, Clone, Copy)]
struct Summary {
    /// Bit 0: some case does not have the feature; 1: some has "any"; 2: some has a number;
    /// 3 + (symbol id mod 61): some has that symbol (a symbol's bit may be shared).
    mask: u64,
    /// The least and greatest numbers.
    min: f64,
    max: f64,
    /// The least weight its cases give the feature.
    min_w: f64,
}

const HAS_ABSENT: u64 = 1;
const HAS_ANY: u64 = 1 << 1;
const HAS_NUMBER: u64 = 1 << 2;

fn symbol_bit(id: u32) -> u64 {
    1 << (3 + id % 61)
}

impl Summary {
    const EMPTY: Summary =
        Summary { mask: 0, min: f64::INFINITY, max: f64::NEG_INFINITY, min_w: f64::INFINITY };

    /// Takes in another subtree's summary: the summary of both together.
    fn merge(&mut self, other: &Summary) {
        self.mask |= other.mask;
        self.min = self.min.min(other.min);
        self.max = self.max.max(other.max);
        self.min_w = self.min_w.min(other.min_w);
    }

    fn add(&mut self, v: Val, w: f64) {
        self.min_w = self.min_w.min(w);
        match v {
            Val::Absent => self.mask |= HAS_ABSENT,
            Val::Any => self.mask |= HAS_ANY,
            Val::Num(x) => {
                self.mask |= HAS_NUMBER;
                self.min = self.min.min(x);
                self.max = self.max.max(x);
            }
            Val::Sym(id) => self.mask |= symbol_bit(id),
        }
    }
}

/// The most rating bands the tree's roots split a kind's cases into.
const RATING_BANDS: u32 = 8;

/// A kind's cases are split into one more rating band per this many cases, up to
/// [`RATING_BANDS`]: a band's tree must be large for its tighter bound to pay for walking
/// one more tree.
const CASES_PER_BAND: usize = 4096;

/// How many rating bands a kind of this many cases is split into.
fn rating_bands(cases: usize) -> u32 {
    (cases / CASES_PER_BAND).clamp(1, RATING_BANDS as usize) as u32
}

/// The rating band of a case: its rating's value, 0 to 1, in `bands` equal steps.
fn rating_band(r: Rating, bands: u32) -> u32 {
    ((r.value() * f64::from(bands)) as u32).min(bands - 1)
}

/// Pushes an empty node (no children, no cases, empty summaries) for `build_node` to fill in.
fn push_node(tree: &mut Tree) -> u32 {
    tree.nodes.push(Node {
        level: 0,
        first_child: 0,
        n_children: 0,
        first_case: 0,
        n_cases: 0,
        max_excess: 0.0,
        max_factor: 0.0,
        min_rank: u32::MAX,
        own_weights: false,
    });
    tree.summaries.extend(std::iter::repeat_n(Summary::EMPTY, features::LEVELS.len()));
    tree.branches.push(Val::Absent);
    (tree.nodes.len() - 1) as u32
}

/// The case index: every case's index entry and the decision tree over them.
#[derive(Debug, Default)]
pub struct CaseIndex {
    feature_ids: BTreeMap<String, u16>,
    feature_names: Vec<String>,
    symbol_ids: BTreeMap<String, u32>,
    symbol_names: Vec<String>,
    /// Cases by slab position.
    slab: Vec<Option<Entry>>,
    free: Vec<u32>,
    /// id -> slab position, in id order.
    by_id: BTreeMap<String, u32>,
    tree: OnceLock<Tree>,
}

impl Clone for CaseIndex {
    fn clone(&self) -> Self {
        CaseIndex {
            feature_ids: self.feature_ids.clone(),
            feature_names: self.feature_names.clone(),
            symbol_ids: self.symbol_ids.clone(),
            symbol_names: self.symbol_names.clone(),
            slab: self.slab.clone(),
            free: self.free.clone(),
            by_id: self.by_id.clone(),
            tree: OnceLock::new(),
        }
    }
}

/// Errors of changing the index.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum IndexError {
    /// More distinct feature names than the index holds.
    #[error("the library has more than {} distinct feature names; the index holds no more", u16::MAX)]
    TooManyFeatures,
}

impl CaseIndex {
    /// An index of no cases: every retrieval finds nothing until cases are inserted.
    pub fn new() -> CaseIndex {
        CaseIndex::default()
    }

    /// How many cases it holds.
    pub fn len(&self) -> usize {
        self.by_id.len()
    }

    /// Whether it holds none.
    pub fn is_empty(&self) -> bool {
        self.by_id.is_empty()
    }

    /// Whether it holds a case of that id.
    pub fn contains(&self, id: &str) -> bool {
        self.by_id.contains_key(id)
    }

    /// The ids, in order.
    pub fn ids(&self) -> impl Iterator<Item = &str> {
        self.by_id.keys().map(String::as_str)
    }

    /// Every feature name the library's cases have used.
    pub fn feature_names(&self) -> impl Iterator<Item = &str> {
        self.feature_ids.keys().map(String::as_str)
    }

    /// The entry of a case, rebuilt from the index.
    pub fn get(&self, id: &str) -> Option<IndexEntry> {
        let e = self.slab[*self.by_id.get(id)? as usize].as_ref()?;
        Some(IndexEntry {
            id: e.id.clone(),
            name: e.name.clone(),
            kind: e.kind,
            index: e
                .vals
                .iter()
                .map(|(f, v)| (self.feature_names[*f as usize].clone(), self.value(*v)))
                .collect(),
            weights: e.weights.iter().map(|(f, w)| (self.feature_names[*f as usize].clone(), *w)).collect(),
            rating: e.rating,
        })
    }

    fn value(&self, v: Val) -> IndexValue {
        match v {
            Val::Absent | Val::Any => IndexValue::Any,
            Val::Num(x) => IndexValue::Number(x),
            Val::Sym(s) => IndexValue::Symbol(self.symbol_names[s as usize].clone()),
        }
    }

    fn value_text(&self, v: Val) -> Option<String> {
        match v {
            Val::Absent => None,
            other => Some(self.value(other).to_string()),
        }
    }

    fn feature_id(&mut self, name: &str) -> Result<u16, IndexError> {
        if let Some(id) = self.feature_ids.get(name) {
            return Ok(*id);
        }
        let id = u16::try_from(self.feature_names.len()).map_err(|_| IndexError::TooManyFeatures)?;
        self.feature_ids.insert(name.to_string(), id);
        self.feature_names.push(name.to_string());
        Ok(id)
    }

    fn symbol_id(&mut self, name: &str) -> u32 {
        if let Some(id) = self.symbol_ids.get(name) {
            return *id;
        }
        let id = self.symbol_names.len() as u32;
        self.symbol_ids.insert(name.to_string(), id);
        self.symbol_names.push(name.to_string());
        id
    }

    /// Adds a case's entry, or replaces the entry of the same id.
    pub fn insert(&mut self, entry: IndexEntry) -> Result<(), IndexError> {
        let IndexEntry { id, name, kind, index, weights, rating } = entry;
        let index: Vec<(&str, ValueRef<'_>)> =
            index.iter().map(|(k, v)| (k.as_str(), ValueRef::of(v))).collect();
        let weights: Vec<(&str, f64)> = weights.iter().map(|(k, w)| (k.as_str(), *w)).collect();
        self.insert_parts(id, name, kind, &index, &weights, rating)
    }

    /// [`CaseIndex::insert`] from borrowed parts, for a store that reads many entries: `index`
    /// and `weights` are in name order, each name once (as an [`IndexEntry`]'s maps give them).
    pub(crate) fn insert_parts(
        &mut self,
        id: String,
        name: String,
        kind: CaseKind,
        index: &[(&str, ValueRef<'_>)],
        weights: &[(&str, f64)],
        rating: Rating,
    ) -> Result<(), IndexError> {
        let mut vals = Vec::with_capacity(index.len());
        for (name, v) in index {
            let fid = self.feature_id(name)?;
            let val = match v {
                ValueRef::Any => Val::Any,
                ValueRef::Number(x) => Val::Num(*x),
                ValueRef::Symbol(s) => Val::Sym(self.symbol_id(s)),
            };
            vals.push((fid, val));
        }
        vals.sort_by_key(|(f, _)| *f);
        let mut own_weights = Vec::with_capacity(weights.len());
        let mut excess = 0.0;
        for (name, w) in weights {
            own_weights.push((self.feature_id(name)?, *w));
            let default = features::default_weight(name);
            excess += (w - default).max(0.0);
        }
        own_weights.sort_by_key(|(f, _)| *f);
        let e = Entry {
            id: id.clone(),
            name,
            kind,
            vals: vals.into(),
            weights: own_weights.into(),
            rating,
            factor: rating.factor(),
            excess,
        };
        match self.by_id.get(&id) {
            Some(pos) => self.slab[*pos as usize] = Some(e),
            None => {
                let pos = match self.free.pop() {
                    Some(p) => {
                        self.slab[p as usize] = Some(e);
                        p
                    }
                    None => {
                        self.slab.push(Some(e));
                        (self.slab.len() - 1) as u32
                    }
                };
                self.by_id.insert(id, pos);
            }
        }
        self.tree = OnceLock::new();
        Ok(())
    }

    /// Removes a case's entry; whether it was there.
    pub fn remove(&mut self, id: &str) -> bool {
        match self.by_id.remove(id) {
            Some(pos) => {
                self.slab[pos as usize] = None;
                self.free.push(pos);
                self.tree = OnceLock::new();
                true
            }
            None => false,
        }
    }

    /// Sets a case's rating; whether it is there.
    pub fn set_rating(&mut self, id: &str, rating: Rating) -> bool {
        let Some(pos) = self.by_id.get(id) else { return false };
        if let Some(e) = self.slab[*pos as usize].as_mut() {
            e.rating = rating;
            e.factor = rating.factor();
        }
        self.tree = OnceLock::new();
        true
    }

    /// Builds the decision tree now (it is otherwise built by the first query after a change).
    pub fn build(&self) {
        let _ = self.tree();
    }

    fn tree(&self) -> &Tree {
        self.tree.get_or_init(|| self.build_tree())
    }

    fn build_tree(&self) -> Tree {
        let mut tree = Tree {
            level_fids: features::LEVELS.iter().map(|l| self.feature_ids.get(*l).copied()).collect(),
            rank: vec![u32::MAX; self.slab.len()],
            ..Tree::default()
        };
        for (r, pos) in self.by_id.values().enumerate() {
            tree.rank[*pos as usize] = r as u32;
        }
        // One tree per kind, and within a kind one per group of cases whose scores are bounded
        // alike: the cases with weights of their own apart (a case's weights loosen the bounds
        // of every subtree it is in), then, in a large library, by rating band (the factor of
        // a band bounds its cases' scores far tighter than the best factor of the library).
        let mut per_kind: BTreeMap<CaseKind, usize> = BTreeMap::new();
        for &p in self.by_id.values() {
            *per_kind.entry(self.entry(p).kind).or_default() += 1;
        }
        let mut groups: BTreeMap<(CaseKind, bool, u32), Vec<u32>> = BTreeMap::new();
        for &p in self.by_id.values() {
            let e = self.entry(p);
            let bands = rating_bands(per_kind.get(&e.kind).copied().unwrap_or(0));
            groups.entry((e.kind, !e.weights.is_empty(), rating_band(e.rating, bands))).or_default().push(p);
        }
        let mut scratch = Vec::new();
        for ((kind, _, _), mut cases) in groups {
            let root = push_node(&mut tree);
            self.build_node(&mut tree, &mut scratch, root, &mut cases, 0);
            tree.roots.push((kind, root));
            let root = push_node(&mut tree);
            self.build_node(&mut tree, &mut scratch, root, &mut cases, 1);
            tree.roots_past_first.push((kind, root));
        }
        let n_levels = features::LEVELS.len();
        tree.masks = tree.summaries.iter().map(|s| s.mask).collect();
        tree.numeric_levels = (0..n_levels)
            .filter(|l| tree.summaries.iter().skip(*l).step_by(n_levels).any(|s| s.mask & HAS_NUMBER != 0))
            .collect();
        tree.numeric_slot = (0..n_levels).map(|l| tree.numeric_levels.iter().position(|n| *n == l)).collect();
        tree.ranges = tree
            .summaries
            .chunks(n_levels)
            .flat_map(|node| tree.numeric_levels.iter().map(|l| (node[*l].min, node[*l].max)))
            .collect();
        tree.min_w = tree.summaries.iter().map(|s| s.min_w).collect();
        tree.summaries = Vec::new();
        tree
    }

    fn entry(&self, pos: u32) -> &Entry {
        // Every slab position the tree or by_id holds is occupied: positions are freed only
        // by `remove`, which takes them out of by_id and drops the tree.
        #[allow(clippy::expect_used)]
        self.slab[pos as usize].as_ref().expect("an indexed slab position is occupied")
    }

    /// Fills in node `at` (already pushed) over `cases` and its subtree, branching from
    /// `level` on (the levels above it are decided by the node's path, but for the first level
    /// in the forest that skips it); then its bounds and summaries: a leaf's from
    /// its cases, an inner node's from its children's (the same maxima, minima and unions,
    /// computed once per node instead of once per case and level above it). `scratch` is room
    /// for the sort, reused from node to node.
    fn build_node(
        &self,
        tree: &mut Tree,
        scratch: &mut Vec<Keyed>,
        at: u32,
        cases: &mut [u32],
        level: usize,
    ) {
        let n_levels = features::LEVELS.len();
        let base = at as usize * n_levels;
        if cases.len() <= BUCKET || level >= n_levels {
            let (mut max_excess, mut max_factor, mut min_rank) = (0.0f64, 0.0f64, u32::MAX);
            let mut own_weights = false;
            for p in cases.iter() {
                let e = self.entry(*p);
                own_weights |= !e.weights.is_empty();
                max_excess = max_excess.max(e.excess);
                max_factor = max_factor.max(e.factor);
                min_rank = min_rank.min(tree.rank[*p as usize]);
                for (l, fid) in tree.level_fids.iter().enumerate() {
                    let default = features::default_weight(features::LEVELS[l]);
                    let summary = &mut tree.summaries[base + l];
                    match fid {
                        Some(f) => summary.add(e.val(*f), e.weight(*f, default)),
                        None => summary.add(Val::Absent, default),
                    }
                }
            }
            let first_case = tree.leaf_cases.len() as u32;
            tree.leaf_cases.extend_from_slice(cases);
            for p in cases.iter() {
                let e = self.entry(*p);
                tree.leaf_vals
                    .extend(tree.level_fids.iter().map(|fid| fid.map_or(Val::Absent, |f| e.val(f))));
                tree.leaf_factor.push(e.factor);
                tree.leaf_own_weights.push(!e.weights.is_empty());
            }
            let node = &mut tree.nodes[at as usize];
            node.level = level as u8;
            node.first_case = first_case;
            node.n_cases = cases.len() as u32;
            node.max_excess = max_excess;
            node.max_factor = max_factor;
            node.min_rank = min_rank;
            node.own_weights = own_weights;
            return;
        }
        // Sort by this level's value, then by id order, so groups come out deterministic: each
        // case's value is looked up once, into a key that orders as `Val::cmp` then the rank.
        let fid = tree.level_fids[level];
        scratch.clear();
        scratch.extend(cases.iter().map(|&p| {
            let v = fid.map_or(Val::Absent, |f| self.entry(p).val(f));
            Keyed { key: v.order_key() << 32 | u128::from(tree.rank[p as usize]), pos: p }
        }));
        // Ranks are distinct, so the keys are: an unstable sort gives the one order.
        scratch.sort_unstable_by_key(|k| k.key);
        let mut groups: Vec<std::ops::Range<usize>> = Vec::new();
        let mut start = 0;
        for i in 1..=scratch.len() {
            if i == scratch.len() || scratch[i].key >> 32 != scratch[start].key >> 32 {
                groups.push(start..i);
                start = i;
            }
        }
        for (slot, k) in cases.iter_mut().zip(scratch.iter()) {
            *slot = k.pos;
        }
        let first_child = tree.nodes.len() as u32;
        for _ in &groups {
            push_node(tree);
        }
        {
            let node = &mut tree.nodes[at as usize];
            node.level = level as u8;
            node.first_child = first_child;
            node.n_children = groups.len() as u32;
        }
        for (i, group) in groups.iter().enumerate() {
            tree.branches[first_child as usize + i] =
                fid.map_or(Val::Absent, |f| self.entry(cases[group.start]).val(f));
            self.build_node(tree, scratch, first_child + i as u32, &mut cases[group.clone()], level + 1);
        }
        let (mut max_excess, mut max_factor, mut min_rank) = (0.0f64, 0.0f64, u32::MAX);
        let mut own_weights = false;
        for c in first_child as usize..first_child as usize + groups.len() {
            let child = &tree.nodes[c];
            own_weights |= child.own_weights;
            max_excess = max_excess.max(child.max_excess);
            max_factor = max_factor.max(child.max_factor);
            min_rank = min_rank.min(child.min_rank);
            for l in 0..n_levels {
                let summary = tree.summaries[c * n_levels + l];
                tree.summaries[base + l].merge(&summary);
            }
        }
        let node = &mut tree.nodes[at as usize];
        node.max_excess = max_excess;
        node.max_factor = max_factor;
        node.min_rank = min_rank;
        node.own_weights = own_weights;
    }

    fn compile(&self, q: &Query) -> CQuery {
        let mut features_out = Vec::with_capacity(q.features.len());
        for (name, v) in &q.features {
            let val = match v {
                IndexValue::Any => continue,
                IndexValue::Number(x) => QVal::Num(*x),
                IndexValue::Symbol(s) => QVal::Sym(self.symbol_ids.get(s).copied()),
            };
            features_out.push(QFeature {
                name: name.clone(),
                asked: v.to_string(),
                fid: self.feature_ids.get(name).copied(),
                val,
                span: features::numeric_span(name),
                default_w: features::default_weight(name),
                order: features::LEVELS.iter().position(|l| l == name).unwrap_or(features::LEVELS.len()),
            });
        }
        let levels = features::LEVELS
            .iter()
            .enumerate()
            .filter_map(|(l, name)| features_out.iter().position(|f| f.name == *name).map(|i| (l, i)))
            .collect();
        let w_default = features_out.iter().map(|f| f.default_w).sum();
        let all_levels = features_out.iter().all(|f| f.order < features::LEVELS.len());
        let first_level_tells =
            features_out.iter().any(|f| f.order == 0 && !matches!(f.val, QVal::Sym(None)));
        let inv_w_default = if w_default > 0.0 { 1.0 / w_default } else { 0.0 };
        CQuery {
            kind: q.kind,
            features: features_out,
            levels,
            w_default,
            inv_w_default,
            all_levels,
            first_level_tells,
        }
    }

    /// The best `n` cases for a query, best first, found by walking the decision tree.
    pub fn retrieve(&self, query: &Query, n: usize) -> Vec<Match> {
        if n == 0 {
            return Vec::new();
        }
        let q = self.compile(query);
        let mut search = Search::new(self, &q, n);
        search.run();
        let found: Vec<Cand> = search.best.into_sorted_vec();
        found.iter().enumerate().map(|(i, c)| self.explain(&q, c.pos, i + 1)).collect()
    }

    /// The best `n` cases for a query by scoring every case: the reference the tree walk must
    /// agree with, result for result.
    pub fn retrieve_by_scan(&self, query: &Query, n: usize) -> Vec<Match> {
        let q = self.compile(query);
        let mut all: Vec<Cand> = self
            .by_id
            .values()
            .enumerate()
            .filter_map(|(rank, pos)| {
                let e = self.entry(*pos);
                q.kind.is_none_or(|k| k == e.kind).then(|| Cand {
                    score: score(&q, e).quanta,
                    rank: rank as u32,
                    pos: *pos,
                })
            })
            .collect();
        all.sort();
        all.truncate(n);
        all.iter().enumerate().map(|(i, c)| self.explain(&q, c.pos, i + 1)).collect()
    }

    /// How many tree nodes a query's walk for its best `n` visits (takes out of the frontier
    /// and expands), `n` at least 1: what the walk costs, for benchmarks and tests.
    pub fn nodes_visited(&self, query: &Query, n: usize) -> usize {
        let q = self.compile(query);
        let mut search = Search::new(self, &q, n.max(1));
        search.run();
        search.visited
    }

    /// The tree's size, both forests together.
    pub fn tree_size(&self) -> TreeSize {
        let t = self.tree();
        TreeSize { nodes: t.nodes.len(), leaves: t.nodes.iter().filter(|n| n.n_children == 0).count() }
    }

    fn explain(&self, q: &CQuery, pos: u32, rank: usize) -> Match {
        let e = self.entry(pos);
        let Scored { similarity: sim, quanta } = score(q, e);
        let mut order: Vec<&QFeature> = q.features.iter().collect();
        order.sort_by(|a, b| a.order.cmp(&b.order).then(a.name.cmp(&b.name)));
        let (mut matched, mut unmatched) = (Vec::new(), Vec::new());
        for f in order {
            let (v, w) = match f.fid {
                Some(fid) => (e.val(fid), e.weight(fid, f.default_w)),
                None => (Val::Absent, f.default_w),
            };
            let s = similarity(f, v);
            let fm = FeatureMatch {
                feature: f.name.clone(),
                asked: f.asked.clone(),
                found: self.value_text(v),
                similarity: s,
                weight: w,
            };
            if s >= 1.0 || v == Val::Any { matched.push(fm) } else { unmatched.push(fm) }
        }
        let branch = match unmatched.first() {
            None => Branch::Exact,
            Some(f) => Branch::Nearest { at: f.feature.clone() },
        };
        Match {
            rank,
            case_id: e.id.clone(),
            name: e.name.clone(),
            kind: e.kind,
            score: quanta as f64 * SCORE_QUANTUM,
            similarity: sim,
            rating: e.rating,
            branch,
            matched,
            unmatched,
        }
    }
}

/// A case's place in the sort that groups a node's cases by a level's value.
#[derive(Debug, Clone, Copy)]
struct Keyed {
    /// The value's [`Val::order_key`] in the high bits, the case's id rank in the low 32.
    key: u128,
    /// The case's slab position.
    pos: u32,
}

/// A found case: ordered best first (higher score, then lower id rank).
#[derive(Debug, Clone, Copy)]
struct Cand {
    /// Its score in units of [`SCORE_QUANTUM`], so that equal scores compare equal.
    score: u64,
    rank: u32,
    pos: u32,
}

impl PartialEq for Cand {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Cand {}
impl PartialOrd for Cand {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Cand {
    /// Better is less: a max-heap of candidates has the worst on top.
    fn cmp(&self, other: &Self) -> Ordering {
        other.score.cmp(&self.score).then(self.rank.cmp(&other.rank))
    }
}

/// A subtree waiting in the walk's frontier: ordered best first (greater is better), by its
/// bound, then by its smallest id rank (subtrees are disjoint, so no two tie).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
struct Open {
    bound: u64,
    min_rank: Reverse<u32>,
    node: u32,
    /// How many siblings from `node` on the entry stands for: more than one for the children
    /// of a node that all miss the symbol the query asks at its level, which wait as one
    /// entry (bounded by their parent's summaries) until it is taken out; then each is
    /// bounded on its own. `min_rank` is then their parent's, at most each of theirs.
    count: u32,
}

struct Search<'a> {
    index: &'a CaseIndex,
    tree: &'a Tree,
    q: &'a CQuery,
    n: usize,
    /// The best found so far; the worst of them on top.
    best: BinaryHeap<Cand>,
    /// The subtrees not yet entered whose bound gives them a chance; the best on top.
    open: BinaryHeap<Open>,
    visited: usize,
}

impl<'a> Search<'a> {
    fn new(index: &'a CaseIndex, q: &'a CQuery, n: usize) -> Search<'a> {
        Search {
            index,
            tree: index.tree(),
            q,
            n,
            best: BinaryHeap::with_capacity(n + 1),
            open: BinaryHeap::with_capacity(256),
            visited: 0,
        }
    }

    /// The walk, best first: the roots of the kinds asked go into the frontier (those of the
    /// forest past the first level when the query's first level tells no cases apart); the most
    /// promising subtree (highest bound, then smallest id) is taken out, a leaf's cases are
    /// scored, an inner node's children that still have a chance go in. It ends when the
    /// frontier is empty or its best is hopeless (then so is every other subtree in it).
    fn run(&mut self) {
        let tree = self.tree;
        let roots = if self.q.first_level_tells { &tree.roots } else { &tree.roots_past_first };
        for (k, r) in roots {
            if self.q.kind.is_none_or(|want| want == *k) {
                self.push(*r, 0, 0.0);
            }
        }
        while let Some(top) = self.open.pop() {
            if self.hopeless(top.bound, top.min_rank.0) {
                break;
            }
            if top.count == 1 {
                self.expand(top.node);
            } else {
                for c in top.node..top.node + top.count {
                    self.push(c, 0, 0.0);
                }
            }
        }
    }

    /// Puts a subtree into the frontier unless it is already hopeless; `penalty` is what its
    /// parent's summaries say of the query's level features before `from` (see
    /// [`Search::bound`]).
    fn push(&mut self, at: u32, from: usize, penalty: f64) {
        let bound = self.bound(at, from, penalty);
        let min_rank = self.tree.nodes[at as usize].min_rank;
        if !self.hopeless(bound, min_rank) {
            self.open.push(Open { bound, min_rank: Reverse(min_rank), node: at, count: 1 });
        }
    }

    /// The least penalty (weight times shortfall of similarity) any case under a node can
    /// have on the query's level features `self.q.levels[from..to]`. For each, the node's
    /// summary says the best similarity any of its cases can have there (exact on the levels
    /// its path decided); the least weight a case there gives the feature weighs it.
    fn penalty(&self, at: u32, from: usize, to: usize) -> f64 {
        let node = &self.tree.nodes[at as usize];
        let base = at as usize * features::LEVELS.len();
        let mut penalty = 0.0;
        for &(level, i) in &self.q.levels[from..to] {
            let f = &self.q.features[i];
            // The best similarity to the value asked any case here can have: the mask answers
            // most features; the numbers' range is read only where the query asks a number.
            let mask = self.tree.masks[base + level];
            let any = if mask & HAS_ANY != 0 { ANY_SIMILARITY } else { 0.0 };
            let best = match f.val {
                QVal::Sym(Some(id)) if mask & symbol_bit(id) != 0 => 1.0,
                QVal::Num(x) if mask & HAS_NUMBER != 0 => match (f.span, self.tree.numeric_slot[level]) {
                    // Similarity falls with distance: the nearest end of the range is the best.
                    (Some(_), Some(k)) => {
                        let (min, max) = self.tree.ranges[at as usize * self.tree.numeric_levels.len() + k];
                        features::number_similarity(f.span, x, x.clamp(min, max)).max(any)
                    }
                    // Relative similarity need not fall with distance from the range: no
                    // bound. (A level with a number always has a slot.)
                    _ => 1.0,
                },
                _ => any,
            };
            // Without weights of their own, every case weighs the feature at its default.
            let w = if node.own_weights { self.tree.min_w[base + level] } else { f.default_w };
            penalty += w * (1.0 - best);
        }
        penalty
    }

    /// An upper bound, in quanta, on the score of any case under a node: the penalty on the
    /// query's level features from `from` on by its own summaries, plus `above`, a penalty
    /// at most that of any of its cases on the ones before (its parent's summaries bound
    /// those: they cover a superset of its cases, and are exact on the levels decided). The
    /// penalty bounds the similarity (over the greatest total weight a case there can have),
    /// the best rating factor there the score. Rounding is monotone, so the rounded bound is
    /// at least every rounded score beneath it.
    fn bound(&self, at: u32, from: usize, above: f64) -> u64 {
        let node = &self.tree.nodes[at as usize];
        self.bound_of(above + self.penalty(at, from, self.q.levels.len()), node)
    }

    /// The bound of cases with at least this penalty and a node's greatest weight excess and
    /// rating factor.
    fn bound_of(&self, penalty: f64, node: &Node) -> u64 {
        let w = self.q.w_default + node.max_excess;
        let sim = if w <= 0.0 {
            1.0
        } else if node.max_excess == 0.0 {
            // The common case, without a division (the rounding error is far below `SLACK`).
            (1.0 - penalty * self.q.inv_w_default).max(0.0)
        } else {
            (1.0 - penalty / w).max(0.0)
        };
        quantize_up(sim * node.max_factor + SLACK)
    }

    /// Whether a subtree of this bound and smallest id cannot improve the results: it can
    /// neither beat the worst result kept nor tie it with a smaller id.
    fn hopeless(&self, bound: u64, min_rank: u32) -> bool {
        self.best.len() >= self.n
            && self
                .best
                .peek()
                .is_some_and(|worst| bound < worst.score || (bound == worst.score && min_rank > worst.rank))
    }

    fn offer(&mut self, c: Cand) {
        if self.best.len() < self.n {
            self.best.push(c);
        } else if self.best.peek().is_some_and(|worst| c < *worst) {
            self.best.pop();
            self.best.push(c);
        }
    }

    /// Visits a subtree taken out of the frontier: scores a leaf's cases, or puts the
    /// children into the frontier.
    fn expand(&mut self, at: u32) {
        self.visited += 1;
        let node = &self.tree.nodes[at as usize];
        if node.n_children == 0 {
            let (s, n) = (node.first_case as usize, node.n_cases as usize);
            let n_levels = features::LEVELS.len();
            for j in s..s + n {
                let pos = self.tree.leaf_cases[j];
                let score = if self.q.all_levels && !self.tree.leaf_own_weights[j] {
                    let vals = &self.tree.leaf_vals[j * n_levels..(j + 1) * n_levels];
                    score_levels(self.q, vals, self.tree.leaf_factor[j])
                } else {
                    score(self.q, self.index.entry(pos)).quanta
                };
                self.offer(Cand { score, rank: self.tree.rank[pos as usize], pos });
            }
            return;
        }
        // The node's summaries bound its children's cases on the levels above its own (exactly,
        // where its path decided them): bound those once for all the children.
        let level = usize::from(node.level);
        let from = self.q.levels.partition_point(|&(l, _)| l < level);
        let above = self.penalty(at, 0, from);
        let (first, count) = (node.first_child as usize, node.n_children as usize);
        // Where the query asks a symbol at this level, the children of other symbols (sorted
        // last, by symbol) all miss it: they go in as one entry, unless there is only one.
        let asked = self.q.levels.get(from).filter(|(l, _)| *l == level).map(|(_, i)| &self.q.features[*i]);
        let Some((f, QVal::Sym(id))) = asked.map(|f| (f, f.val)) else {
            for c in first..first + count {
                self.push(c as u32, from, above);
            }
            return;
        };
        let kids = &self.tree.branches[first..first + count];
        let symbols = kids.partition_point(|v| !matches!(v, Val::Sym(_)));
        let hit = id.and_then(|id| {
            let h = symbols + kids[symbols..].partition_point(|v| v.order_key() < Val::Sym(id).order_key());
            (kids.get(h) == Some(&Val::Sym(id))).then_some(h)
        });
        for c in (0..symbols).chain(hit) {
            self.push((first + c) as u32, from, above);
        }
        let w = if node.own_weights {
            self.tree.min_w[at as usize * features::LEVELS.len() + level]
        } else {
            f.default_w
        };
        let missed = above + w + self.penalty(at, from + 1, self.q.levels.len());
        let bound = self.bound_of(missed, node);
        let misses = match hit {
            Some(h) => [(symbols, h), (h + 1, count)],
            None => [(symbols, count), (count, count)],
        };
        for (lo, hi) in misses {
            match hi.saturating_sub(lo) {
                0 => {}
                1 => self.push((first + lo) as u32, from, above),
                n if !self.hopeless(bound, node.min_rank) => self.open.push(Open {
                    bound,
                    min_rank: Reverse(node.min_rank),
                    node: (first + lo) as u32,
                    count: n as u32,
                }),
                _ => {}
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn entry(id: &str, kind: CaseKind, index: &[(&str, IndexValue)]) -> IndexEntry {
        IndexEntry {
            id: id.into(),
            name: format!("case {id}"),
            kind,
            index: index.iter().map(|(k, v)| (k.to_string(), v.clone())).collect(),
            weights: BTreeMap::new(),
            rating: Rating::default(),
        }
    }

    fn sym(s: &str) -> IndexValue {
        IndexValue::symbol(s)
    }

    #[test]
    fn an_exact_match_ranks_first_and_says_what_matched() {
        let mut idx = CaseIndex::new();
        idx.insert(entry(
            "a",
            CaseKind::Task,
            &[("Task", sym("InterceptTask")), ("ENVIRONMENT", sym("SURFACE"))],
        ))
        .unwrap();
        idx.insert(entry(
            "b",
            CaseKind::Task,
            &[("Task", sym("InterceptTask")), ("ENVIRONMENT", sym("AIR"))],
        ))
        .unwrap();
        idx.insert(entry("c", CaseKind::Task, &[("Task", sym("TrackTask")), ("ENVIRONMENT", sym("AIR"))]))
            .unwrap();
        let q = Query::new(Some(CaseKind::Task))
            .with("Task", sym("InterceptTask"))
            .with("ENVIRONMENT", sym("AIR"));
        let m = idx.retrieve(&q, 3);
        assert_eq!(m.iter().map(|m| m.case_id.as_str()).collect::<Vec<_>>(), ["b", "a", "c"]);
        assert_eq!(m[0].branch, Branch::Exact);
        assert_eq!(m[1].branch, Branch::Nearest { at: "ENVIRONMENT".into() });
        assert_eq!(m[2].branch, Branch::Nearest { at: "Task".into() });
        assert_eq!(m[1].unmatched[0].found.as_deref(), Some("SURFACE"));
        assert_eq!(m, idx.retrieve_by_scan(&q, 3));
    }

    #[test]
    fn order_keys_sort_absent_any_numbers_then_symbols() {
        let ordered = [
            Val::Absent,
            Val::Any,
            Val::Num(f64::NEG_INFINITY),
            Val::Num(-1e300),
            Val::Num(-3.5),
            Val::Num(-f64::MIN_POSITIVE),
            Val::Num(-0.0),
            Val::Num(0.0),
            Val::Num(f64::MIN_POSITIVE),
            Val::Num(1.0),
            Val::Num(2.0),
            Val::Num(1e9),
            Val::Num(f64::INFINITY),
            Val::Sym(0),
            Val::Sym(1),
            Val::Sym(u32::MAX),
        ];
        for w in ordered.windows(2) {
            assert!(w[0].order_key() < w[1].order_key(), "{:?} sorts before {:?}", w[0], w[1]);
        }
        let numbers = [-7.25, -1.0, -0.0, 0.0, 0.5, 3.0, 8.0, 1e15];
        for a in numbers {
            for b in numbers {
                assert_eq!(
                    Val::Num(a).order_key().cmp(&Val::Num(b).order_key()),
                    a.total_cmp(&b),
                    "{a} and {b}"
                );
            }
        }
    }
}
