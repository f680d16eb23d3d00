//! What every request handler shares: the case library behind one lock (so concurrent
//! requests cannot interleave writes, and the blocking store is only ever used off the async
//! threads), the token, the limits, the example team, and the permits that bound how many
//! rehearsals run at once.

use crate::error::ApiError;
use armada_cbr::CaseStore;
use armada_mission::team::Team;
use std::sync::{Arc, Mutex};
use tokio::sync::Semaphore;

/// The largest request body the server reads, by default (4 MiB: a plan of a large team is a
/// few hundred KiB).
pub const DEFAULT_BODY_LIMIT: usize = 4 * 1024 * 1024;

/// The most tasks a request may hold, and the most robots a team: planning cost grows with
/// their product (the optimal allocator with its cube), so these bound what one request costs.
pub const MAX_TASKS: usize = 200;
/// See [`MAX_TASKS`].
pub const MAX_ROBOTS: usize = 200;

/// The farthest from the origin a point may be, in map units on either axis: the built-in maps
/// are under a thousand units across, and a point far beyond any map only makes distances,
/// bids and travel times meaningless.
pub const MAX_COORDINATE: f64 = 1_000_000.0;

/// The longest rehearsal, in simulated seconds (four hours).
pub const MAX_SIM_TIME: f64 = 14_400.0;

/// The example team the wizard opens with (`examples/team.toml`).
pub const EXAMPLE_TEAM: &str = include_str!("../../../examples/team.toml");

/// How the server is set up.
pub struct Config {
    /// The case library, which the server shares behind one lock and uses on blocking
    /// threads only.
    pub store: Box<dyn CaseStore + Send>,
    /// How the library is named to clients (its file, or "in memory").
    pub store_name: String,
    /// The token every request must carry, if one is set.
    pub token: Option<String>,
    /// The largest request body read, in bytes.
    pub body_limit: usize,
    /// How many rehearsals may run at once (more wait their turn).
    pub simulations: usize,
    /// The team the wizard opens with.
    pub example_team: Team,
}

impl Config {
    /// A server over this case library, without a token, with the default limits and the
    /// example team.
    pub fn new(store: Box<dyn CaseStore + Send>, store_name: impl Into<String>) -> Config {
        Config {
            store,
            store_name: store_name.into(),
            token: None,
            body_limit: DEFAULT_BODY_LIMIT,
            simulations: 2,
            // Compiled in and checked by the test `the_example_team_reads`: cannot fail.
            #[allow(clippy::expect_used)]
            example_team: Team::from_toml(EXAMPLE_TEAM).expect("examples/team.toml is a valid team"),
        }
    }
}

/// The state handlers share.
#[derive(Clone)]
pub struct AppState {
    /// The case library. One lock for reads and writes: SQLite connections are not shared
    /// between threads, and a write is whole before the next request sees the library.
    store: Arc<Mutex<Box<dyn CaseStore + Send>>>,
    /// How the library is named.
    pub store_name: Arc<str>,
    /// The token, if set.
    pub token: Option<Arc<str>>,
    /// The largest request body taken, in bytes.
    pub body_limit: usize,
    /// One permit per rehearsal that may run at once.
    pub simulations: Arc<Semaphore>,
    /// `examples/team.toml`, the team the wizard opens with.
    pub example_team: Arc<Team>,
}

impl AppState {
    /// The shared state of a configuration.
    pub fn new(config: Config) -> AppState {
        AppState {
            store: Arc::new(Mutex::new(config.store)),
            store_name: config.store_name.into(),
            token: config.token.map(Into::into),
            body_limit: config.body_limit,
            simulations: Arc::new(Semaphore::new(config.simulations.max(1))),
            example_team: Arc::new(config.example_team),
        }
    }

    /// Runs `f` with the case library, on a blocking thread, one caller at a time.
    pub async fn with_store<T, F>(&self, f: F) -> Result<T, ApiError>
    where
        T: Send + 'static,
        F: FnOnce(&mut dyn CaseStore) -> Result<T, ApiError> + Send + 'static,
    {
        let store = self.store.clone();
        blocking(move || {
            let mut guard = store.lock().map_err(|_| {
                ApiError::internal(
                    "the case library is unavailable after an internal failure; restart armada serve",
                )
            })?;
            // A panic in `f` (the planner's, say) must not poison the lock for every later
            // request: it is caught here, with the lock held, and answered as a 500. The
            // library's writes are SQLite transactions, rolled back if they do not finish.
            let store: &mut dyn CaseStore = guard.as_mut();
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| f(store))).unwrap_or_else(|_| {
                Err(ApiError::internal(
                    "the request failed inside the server (a bug: please report what you sent)",
                ))
            })
        })
        .await
    }
}

/// Runs CPU-bound or blocking work off the async threads; a panic in it is a 500, not a
/// crash.
pub async fn blocking<T, F>(f: F) -> Result<T, ApiError>
where
    T: Send + 'static,
    F: FnOnce() -> Result<T, ApiError> + Send + 'static,
{
    tokio::task::spawn_blocking(f)
        .await
        .map_err(|e| ApiError::internal(format!("the request failed inside the server: {e}")))?
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_example_team_reads() {
        assert_eq!(Team::from_toml(EXAMPLE_TEAM).unwrap().robots.len(), 8);
    }
}
