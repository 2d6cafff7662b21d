//! The connected clients and what they last reported, for health checks and the dashboard.

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex, PoisonError};
use std::time::Instant;

use shared::Role;
use shared::protocol::{Access, ClientStats, ClientSummary};

/// One connected client.
#[derive(Clone, Debug)]
pub struct ClientInfo {
    /// What it said it is.
    pub role: Role,
    /// The name it gave.
    pub name: String,
    /// Whether it may change the show.
    pub access: Access,
    /// When it connected.
    pub connected_at: Instant,
    /// What it reported last.
    pub stats: Option<ClientStats>,
    /// Frames it skipped because it read slower than the sensor.
    pub frames_skipped: u64,
}

/// The most clients a status lists.
pub const MAX_LISTED: usize = 64;

/// All clients connected now. Cheap to clone.
#[derive(Clone, Debug, Default)]
pub struct Clients {
    inner: Arc<Mutex<Registry>>,
}

#[derive(Debug, Default)]
struct Registry {
    next_id: u64,
    clients: BTreeMap<u64, ClientInfo>,
}

impl Clients {
    fn lock(&self) -> std::sync::MutexGuard<'_, Registry> {
        // A panic elsewhere cannot leave the registry half-updated: each update is one insert.
        self.inner.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// Registers a client; it stays until [`Clients::remove`].
    pub fn add(&self, role: Role, name: String, access: Access) -> u64 {
        let mut registry = self.lock();
        let id = registry.next_id;
        registry.next_id += 1;
        registry.clients.insert(
            id,
            ClientInfo {
                role,
                name,
                access,
                connected_at: Instant::now(),
                stats: None,
                frames_skipped: 0,
            },
        );
        id
    }

    /// Updates a client's figures.
    pub fn update(&self, id: u64, stats: Option<ClientStats>, frames_skipped: u64) {
        if let Some(client) = self.lock().clients.get_mut(&id) {
            if stats.is_some() {
                client.stats = stats;
            }
            client.frames_skipped = frames_skipped;
        }
    }

    /// Forgets a client.
    pub fn remove(&self, id: u64) {
        self.lock().clients.remove(&id);
    }

    /// How many clients are connected.
    pub fn count(&self) -> usize {
        self.lock().clients.len()
    }

    /// The clients to list, at most [`MAX_LISTED`]: stages and dashboards first (the ones the
    /// operator looks after), then the others, each in connection order. A crowd of previews
    /// cannot make every dashboard's status (or `/healthz`) huge.
    pub fn summaries(&self) -> Vec<ClientSummary> {
        let registry = self.lock();
        let mut listed: Vec<(&u64, &ClientInfo)> = registry.clients.iter().collect();
        listed.sort_by_key(|(id, client)| {
            (!matches!(client.role, Role::Stage | Role::Operator), **id)
        });
        listed
            .into_iter()
            .take(MAX_LISTED)
            .map(|(&id, client)| ClientSummary {
                id,
                role: client.role,
                name: client.name.clone(),
                access: client.access,
                connected_s: client.connected_at.elapsed().as_secs_f32(),
                stats: client.stats.clone(),
                frames_skipped: client.frames_skipped,
            })
            .collect()
    }
}
