//! The case store: where the library lives. A [`CaseStore`] holds cases and keeps a
//! [`CaseIndex`] of them for retrieval. Two stores: [`MemoryStore`] (pure, in memory) and,
//! with the `sqlite` feature, [`sqlite::SqliteStore`] (a database file: the crate's IO edge).
//!
//! Every write checks the case first ([`Case::validate`]: a case with an error is refused,
//! warnings are allowed) and either happens whole or not at all.

#[cfg(feature = "sqlite")]
pub mod damage;
#[cfg(feature = "sqlite")]
pub mod salvage;
#[cfg(feature = "sqlite")]
pub mod sqlite;

use crate::case::{Case, CaseKind, Rating, Verdict};
use crate::index::{CaseIndex, IndexEntry, IndexError, Match};
use crate::query::Query;
use crate::time::Timestamp;
use armada_mission::suggest::did_you_mean;
use armada_mission::validate::{Diagnostic, has_errors};
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt;

/// A line about a case, for listings.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CaseSummary {
    /// The case's id, unique in the library.
    pub id: String,
    /// What the case does, in a line.
    pub name: String,
    /// What the case is for (task, runtime bidder or leader).
    pub kind: CaseKind,
    /// What it is for: its task type, or a runtime case's mission type.
    pub key: Option<String>,
    /// The operator's good and bad verdicts so far.
    pub rating: Rating,
    /// When it last changed.
    pub updated: Timestamp,
}

impl CaseSummary {
    /// The summary of a case.
    pub fn of(case: &Case) -> CaseSummary {
        CaseSummary {
            id: case.id.clone(),
            name: case.name.clone(),
            kind: case.kind,
            key: case.key().map(|v| v.to_string()),
            rating: case.rating,
            updated: case.updated,
        }
    }
}

/// The errors of a case store. Each names the case or the file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StoreError {
    /// No case of that id.
    #[error("no case \"{id}\" in the library{suggestion}")]
    NotFound {
        /// The id asked for.
        id: String,
        /// "; did you mean ...?" where a close id exists.
        suggestion: String,
    },
    /// A case of that id is there already.
    #[error("a case \"{id}\" is already in the library; remove it first, or give the new case another id")]
    Duplicate {
        /// The id asked to be added, which a case in the library already has.
        id: String,
    },
    /// The case has errors.
    #[error("case \"{id}\" is not valid:{}", lines(diagnostics))]
    Invalid {
        /// The case's id.
        id: String,
        /// Its diagnostics (errors and warnings).
        diagnostics: Vec<Diagnostic>,
    },
    /// The file is not a case library this armada can open; it was not touched.
    #[error("{path}: {message}")]
    Refused {
        /// The file, as given.
        path: String,
        /// Why, and what to do.
        message: String,
    },
    /// The file is (or was) a case library but is damaged: SQLite's quick_check found faults, or
    /// its header is garbled, or it is cut short. It was not written; `armada cases salvage`
    /// copies what can still be read into a new library.
    #[error(
        "{path}: the case library is damaged: {problem}\n\
         it was left as it was (armada neither reads nor writes a damaged library); to copy the cases \
         it can still read into a new library: armada cases salvage --db {path} -o NEW.db"
    )]
    Damaged {
        /// The file, as given.
        path: String,
        /// What is wrong with it.
        problem: String,
    },
    /// The database failed: it could not be opened, read or written (not a problem of the input).
    #[error("{path}: {message}")]
    Database {
        /// The file, as given.
        path: String,
        /// SQLite's words for what failed.
        message: String,
    },
    /// The index is full.
    #[error(transparent)]
    Index(#[from] IndexError),
}

fn lines(diagnostics: &[Diagnostic]) -> String {
    diagnostics.iter().map(|d| format!("\n  {d}")).collect()
}

/// Checks that a case may enter a store.
pub fn check_insertable(case: &Case) -> Result<(), StoreError> {
    let diagnostics = case.validate();
    if has_errors(&diagnostics) {
        return Err(StoreError::Invalid { id: case.id.clone(), diagnostics });
    }
    Ok(())
}

/// The NotFound error for an id, with a suggestion from the index.
pub fn not_found(index: &CaseIndex, id: &str) -> StoreError {
    StoreError::NotFound { id: id.to_string(), suggestion: did_you_mean(id, index.ids()) }
}

/// A case library: cases by id, with the index that retrieves them. Reads take `&self`, writes
/// `&mut self`; a batch insert is all or nothing.
pub trait CaseStore {
    /// The index of the cases, for retrieval.
    fn index(&self) -> &CaseIndex;

    /// The case of that id.
    fn get(&self, id: &str) -> Result<Case, StoreError>;

    /// Every case, summarised, by id.
    fn list(&self) -> Result<Vec<CaseSummary>, StoreError>;

    /// Adds a case (refused if its id is taken or it has errors).
    fn insert(&mut self, case: Case) -> Result<(), StoreError>;

    /// Adds cases all together or not at all.
    fn insert_all(&mut self, cases: Vec<Case>) -> Result<(), StoreError>;

    /// Removes a case, giving it back.
    fn remove(&mut self, id: &str) -> Result<Case, StoreError>;

    /// Records the operator's verdict on a case, giving its new rating.
    fn rate(&mut self, id: &str, verdict: Verdict, now: Timestamp) -> Result<Rating, StoreError>;

    /// How many cases it holds.
    fn len(&self) -> usize {
        self.index().len()
    }

    /// Whether it holds none.
    fn is_empty(&self) -> bool {
        self.index().is_empty()
    }

    /// The best `n` cases for a query, best first.
    fn retrieve(&self, query: &Query, n: usize) -> Vec<Match> {
        self.index().retrieve(query, n)
    }

    /// The best case for a query and its ranking entry; none if the library has no case of
    /// the kind asked.
    fn best(&self, query: &Query) -> Result<Option<(Match, Case)>, StoreError> {
        match self.retrieve(query, 1).into_iter().next() {
            Some(m) => {
                let case = self.get(&m.case_id)?;
                Ok(Some((m, case)))
            }
            None => Ok(None),
        }
    }
}

/// Checks a batch: each case valid, no id twice, none taken.
pub fn check_batch(index: &CaseIndex, cases: &[Case]) -> Result<(), StoreError> {
    let mut seen = std::collections::BTreeSet::new();
    for c in cases {
        check_insertable(c)?;
        if index.contains(&c.id) || !seen.insert(c.id.as_str()) {
            return Err(StoreError::Duplicate { id: c.id.clone() });
        }
    }
    Ok(())
}

/// A store in memory: for tests, tools and a planner that needs no file.
#[derive(Debug, Clone, Default)]
pub struct MemoryStore {
    cases: BTreeMap<String, Case>,
    index: CaseIndex,
}

impl MemoryStore {
    /// A store of no cases (not even the built-in ones: [`MemoryStore::with_builtin`] has those).
    pub fn new() -> MemoryStore {
        MemoryStore::default()
    }

    /// A store holding the built-in library, created `now`.
    pub fn with_builtin(now: Timestamp) -> Result<MemoryStore, StoreError> {
        let mut s = MemoryStore::new();
        let cases = crate::builtin::cases(now).map_err(|e| StoreError::Database {
            path: "<built-in library>".into(),
            message: e.to_string(),
        })?;
        s.insert_all(cases)?;
        Ok(s)
    }
}

impl CaseStore for MemoryStore {
    fn index(&self) -> &CaseIndex {
        &self.index
    }

    fn get(&self, id: &str) -> Result<Case, StoreError> {
        self.cases.get(id).cloned().ok_or_else(|| not_found(&self.index, id))
    }

    fn list(&self) -> Result<Vec<CaseSummary>, StoreError> {
        Ok(self.cases.values().map(CaseSummary::of).collect())
    }

    fn insert(&mut self, case: Case) -> Result<(), StoreError> {
        self.insert_all(vec![case])
    }

    fn insert_all(&mut self, cases: Vec<Case>) -> Result<(), StoreError> {
        check_batch(&self.index, &cases)?;
        for (i, c) in cases.iter().enumerate() {
            if let Err(e) = self.index.insert(IndexEntry::from(c)) {
                for done in &cases[..i] {
                    self.index.remove(&done.id);
                }
                return Err(e.into());
            }
        }
        for c in cases {
            self.cases.insert(c.id.clone(), c);
        }
        Ok(())
    }

    fn remove(&mut self, id: &str) -> Result<Case, StoreError> {
        let case = self.cases.remove(id).ok_or_else(|| not_found(&self.index, id))?;
        self.index.remove(id);
        Ok(case)
    }

    fn rate(&mut self, id: &str, verdict: Verdict, now: Timestamp) -> Result<Rating, StoreError> {
        let Some(case) = self.cases.get_mut(id) else { return Err(not_found(&self.index, id)) };
        case.rating = case.rating.with(verdict);
        case.updated = now;
        self.index.set_rating(id, case.rating);
        Ok(case.rating)
    }
}

impl fmt::Display for CaseSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} ({}): {}", self.id, self.kind, self.name)
    }
}
