//! The Zenoh side of the node link: each session's configuration (peer mode, the endpoints
//! given, multicast scouting only where asked, a short lease so a lost PC is noticed within a
//! second, and bounds on what a peer may send) and the keys a show's nodes use.

use super::wire::NodeKey;

/// Where a session listens and whom it calls.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct LinkOptions {
    /// Endpoints to listen on (`tcp/0.0.0.0:7447`); none: Zenoh's default.
    pub listen: Vec<String>,
    /// Endpoints to call (`tcp/192.168.1.20:7447`).
    pub connect: Vec<String>,
    /// Find the other PCs by multicast on the LAN (the theatre's way; tests call by address).
    pub scouting: bool,
}

/// A link to another PC unheard for this long is gone, milliseconds (Zenoh's default is 10 s;
/// a show must know within a second).
pub const LEASE_MS: u64 = 1000;
/// The longest message a peer may send, bytes (a node message is a few kB).
pub const MAX_MESSAGE_BYTES: usize = 64 * 1024;
/// The most PCs one session keeps links with.
pub const MAX_SESSIONS: usize = 32;

/// The session configuration for `options`.
#[cfg(feature = "nodes")]
pub fn config(options: &LinkOptions) -> Result<zenoh::Config, String> {
    let mut config = zenoh::Config::default();
    let list =
        |endpoints: &[String]| serde_json::to_string(endpoints).unwrap_or_else(|_| "[]".to_owned());
    let mut set = |key: &str, value: String| {
        config
            .insert_json5(key, &value)
            .map_err(|err| format!("the node link's setting {key}: {err}"))
    };
    set("mode", "\"peer\"".to_owned())?;
    set("scouting/multicast/enabled", options.scouting.to_string())?;
    if !options.listen.is_empty() {
        set("listen/endpoints", list(&options.listen))?;
    }
    if !options.connect.is_empty() {
        set("connect/endpoints", list(&options.connect))?;
    }
    set("transport/link/tx/lease", LEASE_MS.to_string())?;
    set("transport/link/tx/keep_alive", "4".to_owned())?;
    set(
        "transport/link/rx/max_message_size",
        MAX_MESSAGE_BYTES.to_string(),
    )?;
    set("transport/unicast/max_sessions", MAX_SESSIONS.to_string())?;
    Ok(config)
}

/// The show's part of every key: from the node key, so nodes of two shows on one LAN never
/// mix and there is nothing more to set.
pub fn show_prefix(key: &NodeKey) -> String {
    format!("kehastus/{}", &key.show_id())
}

/// Where node `name` of the show sends its frames.
pub fn bodies_key(key: &NodeKey, name: &str) -> String {
    format!("{}/sensor/{name}/bodies", show_prefix(key))
}

/// Every node's frames.
pub fn all_bodies(key: &NodeKey) -> String {
    format!("{}/sensor/*/bodies", show_prefix(key))
}

/// Node `name`'s presence (a liveliness token: there while the node runs).
pub fn presence_key(key: &NodeKey, name: &str) -> String {
    format!("{}/sensor/{name}", show_prefix(key))
}

/// Every node's presence.
pub fn all_presence(key: &NodeKey) -> String {
    format!("{}/sensor/*", show_prefix(key))
}

/// The node name in a presence or bodies key.
pub fn node_of(key_expr: &str) -> Option<&str> {
    let (_, rest) = key_expr.split_once("/sensor/")?;
    Some(rest.split('/').next().unwrap_or(rest))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_carry_the_show_and_the_node() {
        let key = NodeKey::of_show("a-show-token-of-some-length");
        let bodies = bodies_key(&key, "left");
        assert!(bodies.starts_with("kehastus/") && bodies.ends_with("/sensor/left/bodies"));
        assert_eq!(node_of(&bodies), Some("left"));
        assert_eq!(node_of(&presence_key(&key, "right")), Some("right"));
        let other = NodeKey::of_show("another-show-token");
        assert_ne!(show_prefix(&key), show_prefix(&other));
    }

    #[cfg(feature = "nodes")]
    #[test]
    fn a_session_configuration_is_made() {
        let config = config(&LinkOptions {
            listen: vec!["tcp/127.0.0.2:0".to_owned()],
            connect: vec![],
            scouting: false,
        });
        assert!(config.is_ok(), "{config:?}");
    }
}
