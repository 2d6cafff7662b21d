//! The connected clients and what they last reported, for health checks and the dashboard.

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex, PoisonError};
use std::time::Instant;

use serde::Serialize;
use shared::Role;
use shared::protocol::ClientStats;

/// One connected client.
#[derive(Clone, Debug)]
pub struct ClientInfo {
    /// What it said it is.
    pub role: Role,
    /// The name it gave.
    pub name: String,
    /// When it connected.
    pub connected_at: Instant,
    /// What it reported last.
    pub stats: Option<ClientStats>,
    /// Frames it skipped because it read slower than the sensor.
    pub frames_skipped: u64,
}

/// A summary fit for JSON.
#[derive(Clone, Debug, Serialize)]
pub struct ClientSummary {
    /// The client's number on this bridge.
    pub id: u64,
    /// Its role's name.
    pub role: &'static str,
    /// The name it gave.
    pub name: String,
    /// Seconds since it connected.
    pub connected_s: f32,
    /// Frames drawn per second, as it reported.
    pub frames_drawn_per_s: Option<f32>,
    /// Frames it skipped.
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
    pub fn add(&self, role: Role, name: String) -> u64 {
        let mut registry = self.lock();
        let id = registry.next_id;
        registry.next_id += 1;
        registry.clients.insert(
            id,
            ClientInfo {
                role,
                name,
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
                role: client.role.name(),
                name: client.name.clone(),
                connected_s: client.connected_at.elapsed().as_secs_f32(),
                frames_drawn_per_s: client.stats.as_ref().map(|s| s.frames_drawn_per_s),
                frames_skipped: client.frames_skipped,
            })
            .collect()
    }
}
