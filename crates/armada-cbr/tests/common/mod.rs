//! Helpers shared by the integration tests: temporary directories and small cases.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design
#![allow(dead_code)] // each test binary uses some of the helpers

use armada_cbr::Timestamp;
use armada_cbr::case::{Case, CaseKind, IndexValue, Rating};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// A directory under the system's temp dir, removed when dropped.
pub struct TempDir(PathBuf);

impl TempDir {
    pub fn new(tag: &str) -> TempDir {
        static N: AtomicUsize = AtomicUsize::new(0);
        let n = N.fetch_add(1, Ordering::SeqCst);
        let dir = std::env::temp_dir().join(format!("armada-cbr-{tag}-{}-{n}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        TempDir(dir)
    }

    pub fn path(&self) -> &Path {
        &self.0
    }

    pub fn join(&self, name: &str) -> PathBuf {
        self.0.join(name)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A small valid task case: go to the task's location and stop.
pub fn goto_case(id: &str, index: &[(&str, IndexValue)]) -> Case {
    let mission = armada_cbr::synthetic::goto_mission(id);
    Case {
        id: id.into(),
        name: format!("go to the task ({id})"),
        kind: CaseKind::Task,
        index: index.iter().map(|(k, v)| (k.to_string(), v.clone())).collect(),
        weights: Default::default(),
        slots: vec![
            armada_cbr::Slot {
                fill: armada_cbr::SlotKind::TaskLocation,
                robot: None,
                sub_fsa: None,
                state: Some("Go".into()),
                transition: None,
                param: "Goal_Location".into(),
            },
            armada_cbr::Slot {
                fill: armada_cbr::SlotKind::TaskLocation,
                robot: None,
                sub_fsa: None,
                state: None,
                transition: Some(2),
                param: "Goal_Location".into(),
            },
        ],
        mission,
        author: "test".into(),
        notes: String::new(),
        rating: Rating::default(),
        created: Timestamp(1000),
        updated: Timestamp(1000),
    }
}

pub fn sym(s: &str) -> IndexValue {
    IndexValue::symbol(s)
}
