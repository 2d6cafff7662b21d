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
/// The most bytes of what clients said of themselves (names, problems, backends, outputs) a
/// status carries in full.
pub const MAX_SUPPLIED_BYTES: usize = 4096;
/// A name past [`MAX_SUPPLIED_BYTES`] is cut to this.
const SHORT_NAME_BYTES: usize = 16;

/// The bytes of a client's figures that it wrote itself.
fn supplied_bytes(stats: &ClientStats) -> usize {
    stats.problems.iter().map(String::len).sum::<usize>()
        + stats.backend.as_ref().map_or(0, String::len)
        + stats.output.as_ref().map_or(0, String::len)
}

/// `text` cut to at most `bytes`, on a character boundary.
fn cut_at_char(text: &mut String, bytes: usize) {
    if text.len() > bytes {
        let mut end = bytes;
        while !text.is_char_boundary(end) {
            end -= 1;
        }
        text.truncate(end);
    }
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

    /// How many clients are connected.
    pub fn count(&self) -> usize {
        self.lock().clients.len()
    }

    /// The clients to list, at most [`MAX_LISTED`]: those with the token first, then stages
    /// and dashboards (the ones the operator looks after), then the others, each in connection
    /// order. What they said of themselves (names, problems, backends) fills at most
    /// [`MAX_SUPPLIED_BYTES`]; past it, a name is cut short and problems are left out. A crowd
    /// of previews cannot make every dashboard's status (or `/healthz`) huge.
    pub fn summaries(&self) -> Vec<ClientSummary> {
        let registry = self.lock();
        let mut listed: Vec<(&u64, &ClientInfo)> = registry.clients.iter().collect();
        listed.sort_by_key(|(id, client)| {
            (
                client.access != Access::Control,
                !matches!(client.role, Role::Stage | Role::Operator),
                **id,
            )
        });
        let mut budget = MAX_SUPPLIED_BYTES;
        listed
            .into_iter()
            .take(MAX_LISTED)
            .map(|(&id, client)| {
                let mut name = client.name.clone();
                let mut stats = client.stats.clone();
                let supplied = name.len() + stats.as_ref().map_or(0, supplied_bytes);
                if supplied <= budget {
                    budget -= supplied;
                } else {
                    budget = 0;
                    cut_at_char(&mut name, SHORT_NAME_BYTES);
                    if let Some(stats) = &mut stats {
                        stats.problems.clear();
                    }
                }
                ClientSummary {
                    id,
                    role: client.role,
                    name,
                    access: client.access,
                    connected_s: client.connected_at.elapsed().as_secs_f32(),
                    stats,
                    frames_skipped: client.frames_skipped,
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn what_clients_say_of_themselves_is_bounded_and_token_holders_come_first() {
        let clients = Clients::default();
        let loud = ClientStats {
            problems: vec!["ö".repeat(150); shared::protocol::MAX_PROBLEMS],
            backend: Some("x".repeat(shared::protocol::MAX_BACKEND_BYTES)),
            ..ClientStats::default()
        };
        for n in 0..100 {
            let id = clients.add(Role::Operator, format!("{n:ö>100}"), Access::Watch);
            clients.update(id, Some(loud.clone()), 0);
        }
        let tablet = clients.add(Role::Operator, "tablet".to_owned(), Access::Control);
        let summaries = clients.summaries();
        assert_eq!(summaries.len(), MAX_LISTED);
        assert_eq!(summaries[0].id, tablet, "the token holder first");
        let supplied: usize = summaries
            .iter()
            .map(|c| c.name.len() + c.stats.as_ref().map_or(0, supplied_bytes))
            .sum();
        // The budget, and past it short names and backends.
        let most = MAX_SUPPLIED_BYTES + MAX_LISTED * (SHORT_NAME_BYTES + 32);
        assert!(supplied <= most, "{supplied} bytes");
        let encoded = serde_json::to_string(&summaries).unwrap().len();
        assert!(encoded < 24 * 1024, "{encoded} bytes of JSON");
        assert!(
            summaries
                .iter()
                .all(|c| c.name.is_char_boundary(c.name.len()))
        );
    }
}
