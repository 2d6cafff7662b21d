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

    /// Every client, in connection order.
    pub fn summaries(&self) -> Vec<ClientSummary> {
        self.lock()
            .clients
            .iter()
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
