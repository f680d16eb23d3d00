//! The read-only copy of the case library that planning, assembly and repair read: the
//! store's index as it is and every case it holds, copied out under the store's lock, which is
//! then released, so no request waits on the lock while another plans. A copy is kept until
//! the next write ([`crate::state::AppState::library`]).

use armada_cbr::case::{Case, Rating, Verdict};
use armada_cbr::store::{CaseSummary, StoreError, not_found};
use armada_cbr::time::Timestamp;
use armada_cbr::{CaseIndex, CaseStore};
use std::collections::BTreeMap;

/// The case library as it was when copied; every write is refused.
#[derive(Debug, Clone)]
pub struct Library {
    index: CaseIndex,
    cases: BTreeMap<String, Case>,
    /// Ids the library holds but could not read: the library's own error for each, given
    /// again to whoever asks for that case.
    unreadable: BTreeMap<String, StoreError>,
}

impl Library {
    /// Copies the store: its index and each case it lists.
    pub fn take(store: &dyn CaseStore) -> Result<Library, StoreError> {
        let mut cases = BTreeMap::new();
        let mut unreadable = BTreeMap::new();
        for summary in store.list()? {
            match store.get(&summary.id) {
                Ok(case) => {
                    cases.insert(summary.id, case);
                }
                Err(e) => {
                    unreadable.insert(summary.id, e);
                }
            }
        }
        Ok(Library { index: store.index().clone(), cases, unreadable })
    }

    fn read_only() -> StoreError {
        StoreError::Refused {
            path: "<the server's read-only copy of the case library>".into(),
            message: "the copy is read-only".into(),
        }
    }
}

impl CaseStore for Library {
    fn index(&self) -> &CaseIndex {
        &self.index
    }

    fn get(&self, id: &str) -> Result<Case, StoreError> {
        if let Some(case) = self.cases.get(id) {
            return Ok(case.clone());
        }
        if let Some(e) = self.unreadable.get(id) {
            return Err(e.clone());
        }
        Err(not_found(&self.index, id))
    }

    fn list(&self) -> Result<Vec<CaseSummary>, StoreError> {
        Ok(self.cases.values().map(CaseSummary::of).collect())
    }

    fn insert(&mut self, _: Case) -> Result<(), StoreError> {
        Err(Library::read_only())
    }

    fn insert_all(&mut self, _: Vec<Case>) -> Result<(), StoreError> {
        Err(Library::read_only())
    }

    fn remove(&mut self, _: &str) -> Result<Case, StoreError> {
        Err(Library::read_only())
    }

    fn rate(&mut self, _: &str, _: Verdict, _: Timestamp) -> Result<Rating, StoreError> {
        Err(Library::read_only())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use armada_cbr::{MemoryStore, Query};

    #[test]
    fn a_copy_retrieves_and_reads_as_the_store_does_and_refuses_writes() {
        let store = MemoryStore::with_builtin(Timestamp(0)).unwrap();
        let mut copy = Library::take(&store).unwrap();
        assert_eq!(copy.len(), store.len());
        let q = Query::from_pairs(None, ["TaskType=InterceptTask"]).unwrap();
        assert_eq!(copy.retrieve(&q, 5), store.retrieve(&q, 5));
        assert_eq!(copy.get("intercept-surface").unwrap(), store.get("intercept-surface").unwrap());
        assert!(copy.get("no-such-case").is_err());
        assert!(copy.insert(store.get("intercept-surface").unwrap()).is_err());
    }
}
