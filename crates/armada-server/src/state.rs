//! What every request handler shares: the case library behind one lock (so concurrent
//! requests cannot interleave writes, and the blocking store is only ever used off the async
//! threads) with the read-only copy planning reads ([`Library`]), the token, the limits and
//! timeouts, the example team, and the permits that bound how many heavy jobs and rehearsals
//! run at once ([`AppState::heavy`]: off the async threads, within a time budget).

use crate::error::ApiError;
use crate::library::Library;
use armada_cbr::CaseStore;
use armada_mission::team::Team;
use axum::http::StatusCode;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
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

/// How long a connection may take to send a request's head, by default: counted from when
/// the connection opens or its last response was sent, so it bounds half-sent heads and idle
/// keep-alive connections alike (hyper's `header_read_timeout`).
pub const DEFAULT_HEADER_TIMEOUT: Duration = Duration::from_secs(10);

/// How long reading a request's body may take in all, by default, from when the handler starts
/// reading it (right after the head and the guard).
pub const DEFAULT_BODY_TIMEOUT: Duration = Duration::from_secs(30);

/// The most connections served at once, by default; one more is answered 503 and closed at
/// once. Lowered at start to what the process may open (see `listen::effective_cap`).
pub const DEFAULT_MAX_CONNECTIONS: usize = 4096;

/// The time budget of one heavy request (validation, planning, rehearsal, repair, import,
/// export), by default, from when its work is queued: past it the client gets a 503.
pub const DEFAULT_BUDGET: Duration = Duration::from_secs(60);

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
    /// See [`DEFAULT_HEADER_TIMEOUT`].
    pub header_timeout: Duration,
    /// See [`DEFAULT_BODY_TIMEOUT`].
    pub body_timeout: Duration,
    /// See [`DEFAULT_MAX_CONNECTIONS`]; at least 1.
    pub max_connections: usize,
    /// See [`DEFAULT_BUDGET`].
    pub budget: Duration,
    /// How many heavy jobs run at once (more wait, within their budget); at least 1. By
    /// default the machine's cores.
    pub heavy_jobs: usize,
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
            header_timeout: DEFAULT_HEADER_TIMEOUT,
            body_timeout: DEFAULT_BODY_TIMEOUT,
            max_connections: DEFAULT_MAX_CONNECTIONS,
            budget: DEFAULT_BUDGET,
            heavy_jobs: std::thread::available_parallelism().map_or(2, |n| n.get()),
        }
    }
}

/// The read-only copy of the case store that planning reads, and the store's generation
/// when it was taken (it serves while no write has come since).
struct Copy {
    generation: u64,
    library: Arc<Library>,
}

/// The state handlers share.
#[derive(Clone)]
pub struct AppState {
    /// The case library. One lock for reads and writes: SQLite connections are not shared
    /// between threads, and a write is whole before the next request sees the library. Held
    /// only for a store call or for taking the [`Library`] copy, never across planning.
    store: Arc<Mutex<Box<dyn CaseStore + Send>>>,
    /// How many calls that may write the store have begun ([`AppState::with_store`]; counted
    /// under the store's lock).
    generation: Arc<AtomicU64>,
    /// The last copy taken; its own lock, so handing it out never waits on the store's.
    copy: Arc<Mutex<Option<Copy>>>,
    /// How the library is named.
    pub store_name: Arc<str>,
    /// The token, if set.
    pub token: Option<Arc<str>>,
    /// The largest request body taken, in bytes.
    pub body_limit: usize,
    /// See [`Config::body_timeout`].
    pub body_timeout: Duration,
    /// See [`Config::budget`].
    pub budget: Duration,
    /// One permit per rehearsal that may run at once.
    pub simulations: Arc<Semaphore>,
    /// One permit per heavy job that may run at once ([`AppState::heavy`]).
    pub heavy_jobs: Arc<Semaphore>,
    /// `examples/team.toml`, the team the wizard opens with.
    pub example_team: Arc<Team>,
}

impl AppState {
    /// The shared state of a configuration.
    pub fn new(config: Config) -> AppState {
        AppState {
            store: Arc::new(Mutex::new(config.store)),
            generation: Arc::new(AtomicU64::new(0)),
            copy: Arc::new(Mutex::new(None)),
            store_name: config.store_name.into(),
            token: config.token.map(Into::into),
            body_limit: config.body_limit,
            body_timeout: config.body_timeout,
            budget: config.budget,
            simulations: Arc::new(Semaphore::new(config.simulations.max(1))),
            heavy_jobs: Arc::new(Semaphore::new(config.heavy_jobs.max(1))),
            example_team: Arc::new(config.example_team),
        }
    }

    /// Runs `f` with the case library, on a blocking thread, one caller at a time. `f` may
    /// write: the read-only copy is taken again when next asked for.
    pub async fn with_store<T, F>(&self, f: F) -> Result<T, ApiError>
    where
        T: Send + 'static,
        F: FnOnce(&mut dyn CaseStore) -> Result<T, ApiError> + Send + 'static,
    {
        let store = self.store.clone();
        let generation = self.generation.clone();
        blocking(move || {
            let mut guard = store.lock().map_err(|_| unavailable())?;
            generation.fetch_add(1, Ordering::SeqCst);
            // A panic in `f` must not poison the lock for every later request: it is caught
            // here, with the lock held, and answered as a 500. The library's writes are SQLite
            // transactions, rolled back if they do not finish.
            let store: &mut dyn CaseStore = guard.as_mut();
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| f(store)))
                .unwrap_or_else(|_| Err(panicked()))
        })
        .await
    }

    /// Runs `f` with the case library to read (a listing, a count), on a blocking thread, one
    /// caller at a time; the read-only copy stays.
    pub async fn read_store<T, F>(&self, f: F) -> Result<T, ApiError>
    where
        T: Send + 'static,
        F: FnOnce(&dyn CaseStore) -> Result<T, ApiError> + Send + 'static,
    {
        let store = self.store.clone();
        blocking(move || {
            let guard = store.lock().map_err(|_| unavailable())?;
            let store: &dyn CaseStore = guard.as_ref();
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| f(store)))
                .unwrap_or_else(|_| Err(panicked()))
        })
        .await
    }

    /// The read-only copy of the case library that planning and repair read, so the store's
    /// lock is released before they start: the copy taken after the last write, handed out
    /// without the store's lock, or a new one (taken under the lock, on a blocking thread).
    pub async fn library(&self) -> Result<Arc<Library>, ApiError> {
        {
            let copy = self.copy.lock().map_err(|_| unavailable())?;
            if let Some(c) = copy.as_ref().filter(|c| c.generation == self.generation.load(Ordering::SeqCst))
            {
                return Ok(c.library.clone());
            }
        }
        let (store, generation, copy) = (self.store.clone(), self.generation.clone(), self.copy.clone());
        blocking(move || {
            let guard = store.lock().map_err(|_| unavailable())?;
            // Under the store's lock no write is under way: this copy is of this generation.
            let now = generation.load(Ordering::SeqCst);
            let library = Arc::new(Library::take(guard.as_ref())?);
            drop(guard);
            let mut kept = copy.lock().map_err(|_| unavailable())?;
            *kept = Some(Copy { generation: now, library: library.clone() });
            Ok(library)
        })
        .await
    }

    /// Runs CPU-heavy work off the async threads, at most [`Config::heavy_jobs`] at once,
    /// within [`Config::budget`] from now (the wait for a permit included). Past the budget the
    /// answer is a 503 and the job is told to stop ([`Budget::spent`]); a job that cannot stop
    /// part-way keeps its permit until it ends, so runaway requests never pile up threads.
    pub async fn heavy<T, F>(&self, f: F) -> Result<T, ApiError>
    where
        T: Send + 'static,
        F: FnOnce(&Budget) -> Result<T, ApiError> + Send + 'static,
    {
        self.heavy_with(None, f).await
    }

    /// [`AppState::heavy`] for a rehearsal: a permit of [`AppState::simulations`] too, waited
    /// for within the same budget.
    pub async fn rehearsal<T, F>(&self, f: F) -> Result<T, ApiError>
    where
        T: Send + 'static,
        F: FnOnce(&Budget) -> Result<T, ApiError> + Send + 'static,
    {
        self.heavy_with(Some(&self.simulations), f).await
    }

    async fn heavy_with<T, F>(&self, also: Option<&Arc<Semaphore>>, f: F) -> Result<T, ApiError>
    where
        T: Send + 'static,
        F: FnOnce(&Budget) -> Result<T, ApiError> + Send + 'static,
    {
        let budget = Budget::from_now(self.budget);
        let deadline = tokio::time::Instant::from_std(budget.deadline);
        let wait = |semaphore: Arc<Semaphore>| async move {
            match tokio::time::timeout_at(deadline, semaphore.acquire_owned()).await {
                Ok(Ok(permit)) => Ok(permit),
                Ok(Err(_)) => Err(ApiError::internal("the server is shutting down")),
                Err(_) => Err(busy(self.budget)),
            }
        };
        let also = match also {
            Some(semaphore) => Some(wait(semaphore.clone()).await?),
            None => None,
        };
        let permit = wait(self.heavy_jobs.clone()).await?;
        let for_job = budget.clone();
        let job = tokio::task::spawn_blocking(move || {
            let _permits = (permit, also);
            if for_job.spent() {
                return Err(over_budget(for_job.length));
            }
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| f(&for_job)))
                .unwrap_or_else(|_| Err(panicked()))
        });
        match tokio::time::timeout_at(deadline, job).await {
            Ok(joined) => joined
                .map_err(|e| ApiError::internal(format!("the request failed inside the server: {e}")))?,
            Err(_) => {
                budget.stop();
                Err(over_budget(self.budget))
            }
        }
    }
}

/// A heavy job's time budget: work that can stop part-way (a rehearsal's steps) asks
/// [`Budget::spent`] as it goes and gives up with [`Budget::exceeded`].
#[derive(Clone, Debug)]
pub struct Budget {
    deadline: Instant,
    length: Duration,
    stopped: Arc<AtomicBool>,
}

impl Budget {
    /// A budget of `length` from now.
    pub fn from_now(length: Duration) -> Budget {
        let now = Instant::now();
        Budget {
            deadline: now.checked_add(length).unwrap_or(now + Duration::from_secs(365 * 86_400)),
            length,
            stopped: Arc::new(AtomicBool::new(false)),
        }
    }

    /// A budget that never runs out (for callers outside a request, such as tests).
    pub fn unlimited() -> Budget {
        Budget::from_now(Duration::from_secs(100 * 365 * 86_400))
    }

    /// Whether the job should stop: its time is up, or its client was answered already.
    pub fn spent(&self) -> bool {
        self.stopped.load(Ordering::Relaxed) || Instant::now() >= self.deadline
    }

    /// The error a job that stopped for its budget returns.
    pub fn exceeded(&self) -> ApiError {
        over_budget(self.length)
    }

    fn stop(&self) {
        self.stopped.store(true, Ordering::Relaxed);
    }
}

fn over_budget(length: Duration) -> ApiError {
    ApiError::new(
        StatusCode::SERVICE_UNAVAILABLE,
        format!(
            "expected the request's work to finish within this server's budget of {} per request (armada serve --budget), found it still running: it was given up; send less, or ask the operator for a larger budget",
            seconds(length)
        ),
    )
}

fn busy(length: Duration) -> ApiError {
    ApiError::new(
        StatusCode::SERVICE_UNAVAILABLE,
        format!(
            "the server is busy: every slot for heavy work (validation, planning, rehearsal, repair) stayed taken for this request's budget of {}; try again later",
            seconds(length)
        ),
    )
}

/// A duration for messages: `60 s`, `0.25 s`.
pub fn seconds(d: Duration) -> String {
    format!("{} s", d.as_secs_f64())
}

fn unavailable() -> ApiError {
    ApiError::internal("the case library is unavailable after an internal failure; restart armada serve")
}

fn panicked() -> ApiError {
    ApiError::internal("the request failed inside the server (a bug: please report what you sent)")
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
